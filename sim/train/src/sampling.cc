#include "sampling.h"

#include "actioncache/engine/flow_sampler.h"
#include "actioncache/sim/so101.h"

namespace actioncache::train {
namespace {

class BatchVelocity : public engine::VelocityFn {
 public:
  BatchVelocity(engine::ModelBackend& model, const engine::EncodedBatch& batch)
      : model_(model), batch_(batch) {}
  absl::Status Velocity(absl::Span<const int> rows, absl::Span<const float> x,
                        absl::Span<const float> tau,
                        absl::Span<float> v) override {
    return model_.Velocity(batch_, rows, x, tau, v);
  }

 private:
  engine::ModelBackend& model_;
  const engine::EncodedBatch& batch_;
};

}  // namespace

absl::StatusOr<int> SimImageSize(const engine::ModelInfo& info) {
  if (info.action_dim != sim::kNumJoints || info.observation_spec.empty() ||
      info.observation_spec[0].shape.empty()) {
    return absl::InvalidArgumentError("not a policy for the simulated SO-101");
  }
  return static_cast<int>(info.observation_spec[0].shape[0]);
}

absl::StatusOr<std::vector<std::vector<float>>> DrawChunks(
    engine::ModelBackend& policy,
    absl::Span<const engine::Observation* const> observations,
    absl::Span<const uint64_t> noise_seeds) {
  if (observations.size() != noise_seeds.size()) {
    return absl::InvalidArgumentError("one noise seed per observation");
  }
  const engine::ModelInfo& info = policy.info();
  auto encoded = policy.Encode(observations);
  if (!encoded.ok()) return encoded.status();
  // The sampler's row r is request r.
  std::vector<engine::SampleRequest> requests;
  for (uint64_t seed : noise_seeds) {
    requests.push_back({0, engine::GaussianNoise(seed, info.chunk_size()), {}});
  }
  BatchVelocity velocity(policy, **encoded);
  auto results = engine::SampleBatch(velocity, info.time_convention,
                                     info.num_steps, info.chunk_size(),
                                     std::move(requests));
  if (!results.ok()) return results.status();
  std::vector<std::vector<float>> chunks;
  for (engine::SampleResult& s : *results) chunks.push_back(std::move(s.actions));
  return chunks;
}

}  // namespace actioncache::train
