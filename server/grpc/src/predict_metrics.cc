#include "actioncache/policy_grpc/predict_metrics.h"

#include "actioncache/metrics/metrics_server.h"

namespace actioncache::policy_grpc {
namespace {

prometheus::Histogram::BucketBoundaries Steps(int n) {
  prometheus::Histogram::BucketBoundaries b;
  for (int k = 0; k <= n; ++k) b.push_back(k);
  return b;
}

double Seconds(int64_t us) { return us * 1e-6; }

}  // namespace

PredictMetrics::PredictMetrics(prometheus::Registry& registry, int num_steps)
    : total_(prometheus::BuildCounter()
                 .Name("actioncache_predict_total")
                 .Help("Predict answers by path: hit, miss, fallback, bypass")
                 .Register(registry)),
      seconds_(prometheus::BuildHistogram()
                   .Name("actioncache_predict_seconds")
                   .Help("Predict latency in the server, queue included, by "
                         "path")
                   .Register(registry)),
      stage_(prometheus::BuildHistogram()
                 .Name("actioncache_predict_stage_seconds")
                 .Help("Predict latency by stage: encode, projection, lookup, "
                       "action_head, queue")
                 .Register(registry)),
      nfe_(prometheus::BuildHistogram()
               .Name("actioncache_predict_nfe")
               .Help("Velocity evaluations (NFE) per Predict")
               .Register(registry)
               .Add({}, Steps(num_steps))),
      similarity_(prometheus::BuildHistogram()
                      .Name("actioncache_predict_hit_similarity")
                      .Help("Top-1 cosine similarity of the hits")
                      .Register(registry)
                      .Add({}, prometheus::Histogram::BucketBoundaries{
                                   0.5, 0.7, 0.8, 0.85, 0.9, 0.95, 0.98,
                                   0.99, 0.995, 0.999, 1.0})),
      batch_size_(prometheus::BuildHistogram()
                      .Name("actioncache_predict_batch_size")
                      .Help("Predicts in the batch that served each Predict")
                      .Register(registry)
                      .Add({}, prometheus::Histogram::BucketBoundaries{
                                   1, 2, 4, 8, 16, 32, 64, 128})) {}

void PredictMetrics::Record(const engine::PredictOutput& out, bool looked_up) {
  const char* path = !looked_up           ? "bypass"
                     : out.cache.fallback ? "fallback"
                     : out.cache.hit      ? "hit"
                                          : "miss";
  total_.Add({{"path", path}}).Increment();
  seconds_.Add({{"path", path}}, metrics::LatencyBuckets())
      .Observe(Seconds(out.timing.total_us));
  const engine::Timing& t = out.timing;
  for (const auto& [stage, us] :
       {std::pair{"encode", t.encode_us},
        std::pair{"projection", t.key_projection_us},
        std::pair{"lookup", t.lookup_us},
        std::pair{"action_head", t.action_head_us},
        std::pair{"queue", t.queue_us}}) {
    stage_.Add({{"stage", stage}}, metrics::LatencyBuckets())
        .Observe(Seconds(us));
  }
  nfe_.Observe(out.cache.nfe);
  if (out.cache.hit) similarity_.Observe(out.cache.similarity);
  batch_size_.Observe(t.batch_size);
}

}  // namespace actioncache::policy_grpc
