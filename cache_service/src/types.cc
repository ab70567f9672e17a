#include "actioncache/cache/types.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "actioncache/common/validation.h"

namespace actioncache::cache {

absl::string_view PolicyName(PolicyKind kind) {
  switch (kind) {
    case PolicyKind::kLru: return "lru";
    case PolicyKind::kLfu: return "lfu";
    case PolicyKind::kFifo: return "fifo";
    case PolicyKind::kRandom: return "random";
  }
  return "unknown";
}

absl::StatusOr<PolicyKind> ParsePolicyName(absl::string_view name) {
  for (PolicyKind k : {PolicyKind::kLru, PolicyKind::kLfu, PolicyKind::kFifo,
                       PolicyKind::kRandom}) {
    if (PolicyName(k) == name) return k;
  }
  return absl::InvalidArgumentError(
      absl::StrCat("unknown replacement policy '", name,
                   "' (expected lru, lfu, fifo or random)"));
}

int64_t NamespaceConfig::ValueSize() const {
  int64_t n = static_cast<int64_t>(tau_levels.size());
  for (int64_t dim : value_shape) n *= dim;
  return n;
}

std::vector<int64_t> NamespaceConfig::FullValueShape() const {
  std::vector<int64_t> shape = {static_cast<int64_t>(tau_levels.size())};
  shape.insert(shape.end(), value_shape.begin(), value_shape.end());
  return shape;
}

bool NamespaceConfig::SameBinding(const NamespaceConfig& o) const {
  return key_space_fingerprint == o.key_space_fingerprint &&
         key_dim == o.key_dim && value_shape == o.value_shape &&
         tau_levels == o.tau_levels && policy == o.policy &&
         policy_seed == o.policy_seed;
}

bool NamespaceConfig::operator==(const NamespaceConfig& o) const {
  return SameBinding(o) && capacity == o.capacity &&
         default_t_hit == o.default_t_hit && read_only == o.read_only &&
         pending_ttl == o.pending_ttl &&
         max_episode_entries == o.max_episode_entries;
}

namespace {

constexpr int kMaxKeyDim = 65536;
constexpr int64_t kMaxCapacity = 10'000'000;
constexpr int64_t kMaxValueFloats = 1 << 22;

bool ValidThreshold(float t) { return std::isfinite(t) && t > 0 && t <= 1; }

absl::Status ValidateValueLayout(const NamespaceConfig& c) {
  if (c.value_shape.empty()) {
    return absl::InvalidArgumentError("value_shape must not be empty");
  }
  int64_t n = 1;
  for (int64_t dim : c.value_shape) {
    if (dim < 1 || dim > kMaxValueFloats) {
      return absl::InvalidArgumentError("value_shape dimensions must be >= 1");
    }
    n *= dim;
    if (n > kMaxValueFloats) {
      return absl::InvalidArgumentError("value_shape is too large");
    }
  }
  if (c.tau_levels.empty() || c.tau_levels.size() > 16) {
    return absl::InvalidArgumentError("tau_levels must have 1..16 levels");
  }
  for (float tau : c.tau_levels) {
    if (!std::isfinite(tau) || tau < 0 || tau > 1) {
      return absl::InvalidArgumentError("tau_levels must lie in [0, 1]");
    }
  }
  if (c.ValueSize() > kMaxValueFloats) {
    return absl::InvalidArgumentError("value is too large");
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ValidateNamespaceConfig(const NamespaceConfig& c) {
  if (c.key_space_fingerprint.empty() ||
      c.key_space_fingerprint.size() > kMaxIdLength) {
    return absl::InvalidArgumentError(
        "key_space_fingerprint must have 1..128 characters");
  }
  if (c.key_dim < 1 || c.key_dim > kMaxKeyDim) {
    return absl::InvalidArgumentError("key_dim must be in 1..65536");
  }
  if (c.capacity < 1 || c.capacity > kMaxCapacity) {
    return absl::InvalidArgumentError("capacity must be in 1..10000000");
  }
  if (!ValidThreshold(c.default_t_hit)) {
    return absl::InvalidArgumentError("default_t_hit must be in (0, 1]");
  }
  if (c.pending_ttl < absl::ZeroDuration() || c.max_episode_entries < 0) {
    return absl::InvalidArgumentError(
        "pending_ttl and max_episode_entries must not be negative");
  }
  return ValidateValueLayout(c);
}

double NamespaceStats::hit_rate() const {
  const int64_t lookups = hits + misses;
  return lookups == 0 ? 0.0 : static_cast<double>(hits) / lookups;
}

double NamespaceStats::mean_hit_similarity() const {
  return hits == 0 ? 0.0 : hit_similarity_sum / hits;
}

}  // namespace actioncache::cache
