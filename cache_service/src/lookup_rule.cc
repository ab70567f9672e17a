#include "actioncache/cache/lookup_rule.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/common/validation.h"

namespace actioncache::cache {

absl::Status CheckKeys(absl::Span<const float> keys, int key_dim) {
  const size_t d = key_dim;
  if (keys.empty() || keys.size() % d != 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "key must have key_dim = ", d, " floats, got ", keys.size()));
  }
  RETURN_IF_ERROR(ValidateFinite("key", keys.data(), keys.size()));
  for (size_t row = 0; row < keys.size(); row += d) {
    const float* k = keys.data() + row;
    if (std::all_of(k, k + d, [](float x) { return x == 0.0f; })) {
      return absl::InvalidArgumentError("key has zero norm");
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<float>> PrepareQueries(absl::Span<const float> keys,
                                                  int key_dim,
                                                  const LookupOptions& options) {
  RETURN_IF_ERROR(CheckKeys(keys, key_dim));
  const size_t d = key_dim;
  std::vector<float> queries(keys.begin(), keys.end());
  for (size_t row = 0; row < queries.size(); row += d) {
    float* q = &queries[row];
    if (!NormalizeL2(q, d)) {
      return absl::InvalidArgumentError("key's norm overflows float32");
    }
  }
  if (options.t_hit && !(*options.t_hit > 0 && *options.t_hit <= 1)) {
    return absl::InvalidArgumentError("t_hit must be in (0, 1]");
  }
  const size_t n = keys.size() / d;
  if (!options.steps.empty() && options.steps.size() != n) {
    return absl::InvalidArgumentError(absl::StrCat(
        "lookup has ", n, " keys but ", options.steps.size(), " steps"));
  }
  return queries;
}

float EffectiveTHit(const LookupOptions& options, float default_t_hit) {
  return options.prefill ? 1.0f : options.t_hit.value_or(default_t_hit);
}

std::vector<LookupResult> AnswerLookups(const FlatIndex& index,
                                        const std::vector<float>& queries,
                                        float t_hit,
                                        const LookupOptions& options) {
  const size_t n = queries.size() / index.dim();
  std::vector<LookupResult> results(n);
  auto matches = n == 1 ? std::vector<std::optional<FlatIndex::Match>>{
                              index.TopOne(queries.data())}
                        : index.TopOneBatch(queries.data(), n);
  for (size_t i = 0; i < n; ++i) {
    LookupResult& r = results[i];
    r.t_hit = t_hit;
    if (!matches[i]) continue;
    r.entry_id = matches[i]->id;
    r.similarity = std::min(1.0f, matches[i]->similarity);
    r.hit = !options.prefill && r.similarity >= t_hit;
    if (r.hit && options.with_value) {
      const float* v = index.ValueAt(matches[i]->slot);
      r.value.assign(v, v + index.value_size());
    }
  }
  return results;
}

}  // namespace actioncache::cache
