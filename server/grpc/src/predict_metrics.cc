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

// Index of a path in paths_ and its label, in Record's order.
constexpr std::array<const char*, 4> kPaths = {"hit", "miss", "fallback",
                                               "bypass"};
constexpr std::array<const char*, 5> kStages = {
    "encode", "projection", "lookup", "action_head", "queue"};

PredictMetrics::PredictMetrics(prometheus::Registry& registry, int num_steps)
    : nfe_(prometheus::BuildHistogram()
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
                                   1, 2, 4, 8, 16, 32, 64, 128})) {
  auto& total = prometheus::BuildCounter()
                    .Name("actioncache_predict_total")
                    .Help("Predict answers by path: hit, miss, fallback, bypass")
                    .Register(registry);
  auto& seconds = prometheus::BuildHistogram()
                      .Name("actioncache_predict_seconds")
                      .Help("Predict latency in the server, queue included, by "
                            "path")
                      .Register(registry);
  auto& stage = prometheus::BuildHistogram()
                    .Name("actioncache_predict_stage_seconds")
                    .Help("Predict latency by stage: encode, projection, "
                          "lookup, action_head, queue")
                    .Register(registry);
  const auto buckets = metrics::LatencyBuckets();
  for (size_t i = 0; i < kPaths.size(); ++i) {
    paths_[i] = {&total.Add({{"path", kPaths[i]}}),
                 &seconds.Add({{"path", kPaths[i]}}, buckets)};
  }
  for (size_t i = 0; i < kStages.size(); ++i) {
    stages_[i] = &stage.Add({{"stage", kStages[i]}}, buckets);
  }
}

void PredictMetrics::Record(const engine::PredictOutput& out, bool looked_up) {
  const Path& path = paths_[!looked_up           ? 3
                            : out.cache.fallback ? 2
                            : out.cache.hit      ? 0
                                                 : 1];
  const engine::Timing& t = out.timing;
  path.total->Increment();
  path.seconds->Observe(Seconds(t.total_us));
  const int64_t stage_us[] = {t.encode_us, t.key_projection_us, t.lookup_us,
                              t.action_head_us, t.queue_us};
  for (size_t i = 0; i < stages_.size(); ++i) {
    stages_[i]->Observe(Seconds(stage_us[i]));
  }
  nfe_.Observe(out.cache.nfe);
  if (out.cache.hit) similarity_.Observe(out.cache.similarity);
  batch_size_.Observe(t.batch_size);
}

}  // namespace actioncache::policy_grpc
