#include "cache_binding.h"

#include <algorithm>

#include "absl/strings/str_cat.h"

namespace actioncache::engine {

CacheBinding::CacheBinding(const EngineOptions& o, const ModelInfo& model,
                           std::string fingerprint, cache::Cache* cache)
    : name_(o.cache_namespace),
      num_steps_(model.num_steps),
      n_hit_levels_(o.n_hit_levels),
      cache_(cache) {
  config_.key_space_fingerprint = std::move(fingerprint);
  config_.key_dim = o.key_dim;
  config_.value_shape = {model.action_horizon, model.action_dim};
  config_.tau_levels.clear();
  for (int n_hit : n_hit_levels_) {
    level_steps_.push_back(model.num_steps - n_hit);
    config_.tau_levels.push_back(
        GridTime(model.time_convention, model.num_steps, level_steps_.back()));
  }
  config_.capacity = o.capacity;
  config_.policy = o.policy;
  config_.default_t_hit = o.default_t_hit;
}

int CacheBinding::LevelOf(int n_hit) const {
  auto it = std::find(n_hit_levels_.begin(), n_hit_levels_.end(), n_hit);
  return it == n_hit_levels_.end() ? -1
                                   : static_cast<int>(it - n_hit_levels_.begin());
}

absl::Status CacheBinding::Check(const cache::NamespaceInfo& existing) const {
  const cache::NamespaceConfig& e = existing.config;
  if (e.key_space_fingerprint != config_.key_space_fingerprint) {
    return absl::FailedPreconditionError(absl::StrCat(
        "cache namespace '", name_, "' is bound to key space ",
        e.key_space_fingerprint, ", this server's is ",
        config_.key_space_fingerprint));
  }
  if (e.key_dim != config_.key_dim || e.value_shape != config_.value_shape ||
      e.tau_levels != config_.tau_levels) {
    return absl::FailedPreconditionError(absl::StrCat(
        "cache namespace '", name_,
        "' stores another key dim, chunk shape or tau levels"));
  }
  return absl::OkStatus();
}

void CacheBinding::Invalidate() {
  absl::MutexLock lock(&mu_);
  ready_ = false;
}

absl::Status CacheBinding::Ensure() {
  absl::MutexLock lock(&mu_);
  if (ready_) return absl::OkStatus();
  if (!mismatch_.ok() && absl::Now() - mismatch_at_ < kRecheck) {
    return mismatch_;
  }
  absl::StatusOr<cache::NamespaceInfo> info =
      cache_->CreateNamespace(name_, config_);
  if (info.status().code() == absl::StatusCode::kAlreadyExists) {
    info = cache_->GetNamespace(name_);  // created by another server
  }
  if (!info.ok()) return info.status();
  if (absl::Status s = Check(*info); !s.ok()) {
    mismatch_ = s;
    mismatch_at_ = absl::Now();
    return s;
  }
  mismatch_ = absl::OkStatus();
  ready_ = true;
  return absl::OkStatus();
}

}  // namespace actioncache::engine
