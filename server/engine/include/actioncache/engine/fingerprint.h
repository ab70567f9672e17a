// The key-space fingerprint: what a cache namespace is bound to, so keys
// from another model, key source or projection are refused, never mixed.
//
// Canonical text (every field, in this order; p as a C99 hex float so it
// is exact):
//   "actioncache-key-space|v=<version>|model=<model_name>|source=<source>"
//   "|D=<D>|d=<d>|p=<p as %a>|seed=<seed>|weights=<weights digest>"
// The weights digest (WeightsDigest, SHA-256 of the parameters and
// buffers) ties the key space to the weights: a retrained model with the
// same name gets another fingerprint.
// Fingerprint = 32 lowercase hex digits: FNV-1a 64 of the text, then FNV-1a
// 64 of the text followed by "#2".
#ifndef ACTIONCACHE_ENGINE_FINGERPRINT_H_
#define ACTIONCACHE_ENGINE_FINGERPRINT_H_

#include <cstdint>
#include <string>

#include "actioncache/engine/key_projection.h"

namespace actioncache::engine {

// Bumped whenever the projection's specification changes.
inline constexpr int kProjectionVersion = 1;

struct KeySpace {
  std::string model_name;
  std::string key_source = "key_source";  // the encode() output keyed on
  ProjectionParams projection;
  std::string weights_digest;  // ModelInfo::weights_digest
};

std::string CanonicalKeySpace(const KeySpace& space);
std::string KeySpaceFingerprint(const KeySpace& space);

}  // namespace actioncache::engine

#endif  // ACTIONCACHE_ENGINE_FINGERPRINT_H_
