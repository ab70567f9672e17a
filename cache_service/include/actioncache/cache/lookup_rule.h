// The lookup rule every copy of a namespace applies, the service's and its
// read replicas' alike: keys checked the same way, normalised, the exact
// top-1 of a FlatIndex, a hit at similarity >= T_hit.
#ifndef ACTIONCACHE_CACHE_LOOKUP_RULE_H_
#define ACTIONCACHE_CACHE_LOOKUP_RULE_H_

#include <cstddef>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "actioncache/cache/flat_index.h"
#include "actioncache/cache/types.h"

namespace actioncache::cache {

// INVALID_ARGUMENT unless `keys` is n >= 1 keys of key_dim floats, all
// finite, none of zero norm: what every stored or looked-up key must be.
absl::Status CheckKeys(absl::Span<const float> keys, int key_dim);

// The normalised queries of `keys` (n x key_dim floats): CheckKeys, and
// INVALID_ARGUMENT for T_hit outside (0, 1] or steps that are not one per
// key.
absl::StatusOr<std::vector<float>> PrepareQueries(absl::Span<const float> keys,
                                                  int key_dim,
                                                  const LookupOptions& options);

// The T_hit a lookup uses: 1 for prefill, else its override or `default_t_hit`.
float EffectiveTHit(const LookupOptions& options, float default_t_hit);

// Answers each normalised query (queries.size() / index.dim() of them)
// against `index`. Thread-safety: the caller keeps `index` from changing.
std::vector<LookupResult> AnswerLookups(const FlatIndex& index,
                                        const std::vector<float>& queries,
                                        float t_hit,
                                        const LookupOptions& options);

}  // namespace actioncache::cache

#endif  // ACTIONCACHE_CACHE_LOOKUP_RULE_H_
