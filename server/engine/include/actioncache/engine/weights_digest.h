// A digest of a model's weights, for the key-space fingerprint: a
// retrained or fine-tuned model gets another key space, so it never reads
// the chunks another model's weights made.
//
// SHA-256 (OpenSSL) over every named tensor in the order added: for each,
// its name, dtype name and shape as text, then its bytes (host order,
// contiguous). The same weights saved again give the same digest; one
// changed element gives another.
//
//   WeightsDigest d;
//   for (auto& [name, t] : named_parameters_and_buffers)
//     d.Add(name, "float32", t.shape, t.bytes);
//   std::string hex = d.Finish();   // 64 lowercase hex digits
//
// Thread-safety: one object per thread.
#ifndef ACTIONCACHE_ENGINE_WEIGHTS_DIGEST_H_
#define ACTIONCACHE_ENGINE_WEIGHTS_DIGEST_H_

#include <cstdint>
#include <memory>
#include <string>

#include "absl/strings/string_view.h"
#include "absl/types/span.h"

namespace actioncache::engine {

class WeightsDigest {
 public:
  WeightsDigest();
  ~WeightsDigest();
  WeightsDigest(const WeightsDigest&) = delete;
  WeightsDigest& operator=(const WeightsDigest&) = delete;

  void Add(absl::string_view name, absl::string_view dtype,
           absl::Span<const int64_t> shape, absl::string_view bytes);
  // The digest of everything added; the object is spent afterwards.
  std::string Finish();

 private:
  struct Context;
  std::unique_ptr<Context> ctx_;
};

}  // namespace actioncache::engine

#endif  // ACTIONCACHE_ENGINE_WEIGHTS_DIGEST_H_
