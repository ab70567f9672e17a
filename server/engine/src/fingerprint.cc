#include "actioncache/engine/fingerprint.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace actioncache::engine {
namespace {

uint64_t Fnv1a64(const std::string& s) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : s) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

}  // namespace

std::string CanonicalKeySpace(const KeySpace& s) {
  const ProjectionParams& p = s.projection;
  return absl::StrCat("actioncache-key-space|v=", kProjectionVersion,
                      "|model=", s.model_name, "|source=", s.key_source,
                      "|D=", p.source_dim, "|d=", p.key_dim, "|p=",
                      absl::StrFormat("%a", p.density), "|seed=", p.seed,
                      "|weights=", s.weights_digest);
}

std::string KeySpaceFingerprint(const KeySpace& s) {
  const std::string text = CanonicalKeySpace(s);
  return absl::StrFormat("%016x%016x", Fnv1a64(text),
                         Fnv1a64(text + "#2"));
}

}  // namespace actioncache::engine
