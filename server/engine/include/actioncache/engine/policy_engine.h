// Start here for the inference side. PolicyEngine turns observations into
// action chunks: it batches concurrent Predict calls, encodes them, builds
// cache keys, asks the cache, and runs the flow sampler with warm starts
// for the hits (DESIGN sections 4 and 5).
//
//   per batch:  encode -> k = R h -> LookupBatch -> decide hit / miss
//               -> SampleBatch (misses from step 0, hits from N - N_hit)
//               -> answer every request -> stage the misses' captured
//                  chunks in the background
//
// Episodes belong to the cache, not to the engine: StartEpisode registers
// one (and its owner robot) there, each lookup tells the cache the step it
// serves, and EndEpisode commits exactly the staged steps the robot names,
// or aborts. The engine keeps no episode state another replica would need.
//
// The cache is any cache::Cache: the embedded library or a RemoteCache.
// When the cache fails or is slow (its own deadline), the batch runs at
// full NFE and each answer says fallback = true; nothing is staged.
//
// Thread-safety: Predict may be called from any thread; callbacks run on
// the engine's worker thread. The engine owns its worker and stager
// threads; the destructor answers queued calls with UNAVAILABLE.
#ifndef ACTIONCACHE_ENGINE_POLICY_ENGINE_H_
#define ACTIONCACHE_ENGINE_POLICY_ENGINE_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "actioncache/cache/cache.h"
#include "actioncache/engine/model.h"

namespace actioncache::engine {

struct EngineOptions {
  // Batching: a batch closes at max_batch requests or when its oldest
  // request has waited max_queue_delay. A longer delay fills batches at
  // low load at the price of latency; 0 runs whatever is queued at once.
  int max_batch = 32;
  absl::Duration max_queue_delay = absl::Milliseconds(2);
  // Requests waiting beyond this are refused with RESOURCE_EXHAUSTED.
  int max_queue = 1024;

  // Cache namespace, created on first use if missing.
  std::string cache_namespace = "default";
  int key_dim = 500;        // d
  double density = 0.01;    // p
  uint64_t projection_seed = 0;
  // Threads one key projection uses (ProjectionParams::threads).
  int projection_threads = 1;
  float default_t_hit = 0.85f;
  // Steps run after a hit; the namespace stores one chunk per allowed
  // value, captured at step N - N_hit on a miss.
  int default_n_hit = 1;
  std::vector<int> n_hit_levels = {1};
  int64_t capacity = 3000;
  cache::PolicyKind policy = cache::PolicyKind::kLru;
  // Denoising steps of a full generation; 0 uses the model's N. Fewer
  // steps is the "base NFE" baseline of the paper (e.g. 1).
  int num_steps = 0;
  // While a batch's lookup is in flight (on a helper thread), the batch's
  // thread keeps the action head's weights in the CPU's caches
  // (ModelBackend::PrefetchHead), so a step after the lookup starts warm.
  // Pays where other busy processes share the cores and evict them (the
  // simulated fleet); costs a thread hand-off per lookup where not.
  bool prefetch_head = false;
  // How long a commit waits for staged steps still in flight (from this or
  // another server). Used by an embedded cache; a cache_service applies
  // its own --stage_wait_ms.
  absl::Duration stage_wait = absl::Seconds(2);
};

struct PredictOptions {
  bool bypass_cache = false;     // no lookup, no staging
  bool read_only_cache = false;  // lookup without metadata update or staging
  std::optional<float> t_hit;
  std::optional<int> n_hit;
  std::optional<uint64_t> noise_seed;
};

struct PredictInput {
  std::string episode_id;
  std::string robot_id;  // staged and counted only if the episode's owner
  int64_t step = 0;
  Observation observation;
  PredictOptions options;
  absl::Time deadline = absl::InfiniteFuture();
};

struct CacheDecision {
  bool hit = false;
  float similarity = -1.0f;
  cache::EntryId entry_id = 0;
  int nfe = 0;
  bool staged = false;
  bool fallback = false;
  float t_hit = 0.0f;
  absl::Duration replica_staleness;  // a near cache's (LookupResult's)
};

struct Timing {
  int64_t encode_us = 0;
  int64_t key_projection_us = 0;
  int64_t lookup_us = 0;
  int64_t action_head_us = 0;
  int64_t queue_us = 0;
  int64_t total_us = 0;
  int batch_size = 0;
};

struct PredictOutput {
  std::vector<float> actions;  // H x A
  CacheDecision cache;
  Timing timing;
};

struct EpisodeStartResult {
  // The cache could not register the episode; it runs without the cache.
  bool cache_unavailable = false;
};

struct EpisodeEnd {
  std::string episode_id;
  std::string robot_id;
  std::string request_id;  // idempotency key of the commit or abort
  bool success = false;    // commit (true) or abort
  // Success: the steps whose answers said staged; exactly these commit.
  std::vector<int64_t> staged_steps;
};

struct EpisodeEndResult {
  int64_t cache_entries = 0;  // committed (success) or discarded
  cache::EpisodeCounts counts;
  // The cache was unreachable: the outcome was not applied, and the
  // episode expires there.
  bool cache_unavailable = false;
};

struct EngineStats {
  int64_t predictions = 0, hits = 0, misses = 0, fallbacks = 0, staged = 0,
          stage_failures = 0, batches = 0;
};

class PolicyEngine {
 public:
  using Callback = std::function<void(absl::StatusOr<PredictOutput>)>;

  // `model` and `cache` are not owned and must outlive the engine; `cache`
  // may be null (no caching). Fails if the projection cannot be built.
  static absl::StatusOr<std::unique_ptr<PolicyEngine>> Create(
      const EngineOptions& options, ModelBackend* model, cache::Cache* cache);
  virtual ~PolicyEngine() = default;

  // Validates now (INVALID_ARGUMENT answers at once, before the model),
  // then queues; `done` runs exactly once.
  virtual void Predict(PredictInput input, Callback done) = 0;
  // Blocking convenience wrapper around Predict.
  absl::StatusOr<PredictOutput> PredictSync(PredictInput input);

  // Registers the episode with the cache (no-op without one). ALREADY_
  // EXISTS for an id another robot started; cache trouble is not an error.
  virtual absl::StatusOr<EpisodeStartResult> StartEpisode(
      const std::string& episode_id, const std::string& robot_id,
      const std::string& task) = 0;
  // Ends the episode: batches stop waiting for it, and the cache commits
  // (success) or aborts it. Blocks on the cache's durable commit.
  virtual absl::StatusOr<EpisodeEndResult> EndEpisode(
      const EpisodeEnd& end) = 0;

  virtual const std::string& fingerprint() const = 0;
  // N in force: EngineOptions::num_steps, or the model's.
  virtual int num_steps() const = 0;
  virtual const EngineOptions& options() const = 0;
  virtual EngineStats stats() const = 0;
  // Blocks until every queued staging write has been sent.
  virtual void FlushStaging() = 0;
};

}  // namespace actioncache::engine

#endif  // ACTIONCACHE_ENGINE_POLICY_ENGINE_H_
