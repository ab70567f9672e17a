// The engine's cache namespace (internal): its config derived from the
// model and the engine options, and a lazy, retrying set-up so a server
// can start while the cache service is still down, and rebinds when the
// namespace is dropped (and recreated) while it runs.
//
// Thread-safety: Ensure may be called from any thread.
#ifndef ACTIONCACHE_ENGINE_SRC_CACHE_BINDING_H_
#define ACTIONCACHE_ENGINE_SRC_CACHE_BINDING_H_

#include <atomic>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "actioncache/cache/cache.h"
#include "actioncache/engine/model.h"
#include "actioncache/engine/policy_engine.h"

namespace actioncache::engine {

class CacheBinding {
 public:
  CacheBinding(const EngineOptions& options, const ModelInfo& model,
               std::string fingerprint, cache::Cache* cache);

  // OK once the namespace exists with a compatible binding (creating it if
  // missing). FAILED_PRECONDITION if it is bound to another key space or
  // layout, rechecked every kRecheck (an operator may drop and recreate
  // it); other errors (cache down) are retried next call.
  absl::Status Ensure();
  // The namespace was not found: the next Ensure creates it again.
  void Invalidate();
  // Asks the cache whether the namespace is gone (NOT_FOUND), to tell a
  // dropped namespace from an unknown episode.
  bool NamespaceMissing() const {
    return absl::IsNotFound(cache_->GetNamespace(name_).status());
  }

  static constexpr absl::Duration kRecheck = absl::Seconds(5);

  const std::string& name() const { return name_; }
  const std::string& fingerprint() const { return config_.key_space_fingerprint; }
  cache::Cache* cache() const { return cache_; }
  // Capture step of each level (N - N_hit), in level order.
  const std::vector<int>& level_steps() const { return level_steps_; }
  // The N_hit of each level, in level order.
  const std::vector<int>& n_hit_levels() const { return n_hit_levels_; }
  // Index of the level that serves `n_hit`, or -1.
  int LevelOf(int n_hit) const;

 private:
  absl::Status Check(const cache::NamespaceInfo& existing) const;

  const std::string name_;
  const int num_steps_;
  const std::vector<int> n_hit_levels_;
  std::vector<int> level_steps_;
  cache::NamespaceConfig config_;
  cache::Cache* const cache_;

  absl::Mutex mu_;
  bool ready_ ABSL_GUARDED_BY(mu_) = false;
  absl::Status mismatch_ ABSL_GUARDED_BY(mu_);
  absl::Time mismatch_at_ ABSL_GUARDED_BY(mu_);
};

}  // namespace actioncache::engine

#endif  // ACTIONCACHE_ENGINE_SRC_CACHE_BINDING_H_
