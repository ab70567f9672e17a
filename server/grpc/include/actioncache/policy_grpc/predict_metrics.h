// Prometheus metrics of the Predicts a policy_server answers:
//
//   actioncache_predict_total{path}                counter: answers by path
//   actioncache_predict_seconds{path}              histogram: whole call,
//                                                  queue included
//   actioncache_predict_stage_seconds{stage}       histogram: encode,
//                                                  projection, lookup,
//                                                  action_head, queue
//   actioncache_predict_nfe                        histogram: velocity calls
//   actioncache_predict_hit_similarity             histogram: top-1 s of hits
//   actioncache_predict_batch_size                 histogram: rows per batch
//
// path is "hit", "miss" (looked up, no hit), "fallback" (the cache failed
// or was slow: full NFE) or "bypass" (no lookup: bypass_cache, or no cache).
//
// Thread-safety: Record may be called from any thread.
#ifndef ACTIONCACHE_POLICY_GRPC_PREDICT_METRICS_H_
#define ACTIONCACHE_POLICY_GRPC_PREDICT_METRICS_H_

#include <prometheus/counter.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include <array>

#include "actioncache/engine/policy_engine.h"

namespace actioncache::policy_grpc {

class PredictMetrics {
 public:
  // `num_steps` N bounds the NFE buckets. The registry must outlive this.
  PredictMetrics(prometheus::Registry& registry, int num_steps);

  // `looked_up`: the Predict went to the cache (not bypassed, a cache set).
  void Record(const engine::PredictOutput& out, bool looked_up);

 private:
  // The series of one path (hit, miss, fallback, bypass) and one stage,
  // resolved once here so Record does no label lookups.
  struct Path {
    prometheus::Counter* total;
    prometheus::Histogram* seconds;
  };
  std::array<Path, 4> paths_;
  std::array<prometheus::Histogram*, 5> stages_;
  prometheus::Histogram& nfe_;
  prometheus::Histogram& similarity_;
  prometheus::Histogram& batch_size_;
};

}  // namespace actioncache::policy_grpc

#endif  // ACTIONCACHE_POLICY_GRPC_PREDICT_METRICS_H_
