#include "actioncache/engine/weights_digest.h"

#include <openssl/evp.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"

namespace actioncache::engine {

struct WeightsDigest::Context {
  EVP_MD_CTX* md = EVP_MD_CTX_new();
  ~Context() { EVP_MD_CTX_free(md); }
  void Update(absl::string_view s) { EVP_DigestUpdate(md, s.data(), s.size()); }
};

WeightsDigest::WeightsDigest() : ctx_(std::make_unique<Context>()) {
  EVP_DigestInit_ex(ctx_->md, EVP_sha256(), nullptr);
}

WeightsDigest::~WeightsDigest() = default;

void WeightsDigest::Add(absl::string_view name, absl::string_view dtype,
                        absl::Span<const int64_t> shape,
                        absl::string_view bytes) {
  // The header is length-prefixed so that no two tensors' texts run into
  // each other ambiguously.
  const std::string header = absl::StrCat(
      name, "|", dtype, "|", absl::StrJoin(shape, ","), "|", bytes.size());
  ctx_->Update(absl::StrCat(header.size(), ":", header));
  ctx_->Update(bytes);
}

std::string WeightsDigest::Finish() {
  unsigned char out[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  EVP_DigestFinal_ex(ctx_->md, out, &n);
  std::string hex;
  for (unsigned int i = 0; i < n; ++i) absl::StrAppendFormat(&hex, "%02x", out[i]);
  return hex;
}

}  // namespace actioncache::engine
