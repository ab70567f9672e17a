// What the LibTorch backends share (TorchScript and AOTInductor): dtype
// mapping, errors, stacking observations into batches, encode() outputs
// kept as named tensors, the key projection where the model runs, and the
// OpenBLAS thread count. Includes LibTorch: only for backend .cc files.
#ifndef ACTIONCACHE_ENGINE_SRC_TORCH_SUPPORT_H_
#define ACTIONCACHE_ENGINE_SRC_TORCH_SUPPORT_H_

#include <torch/script.h>

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "actioncache/engine/model.h"
#include "actioncache/engine/prompt_template.h"
#include "actioncache/engine/tokenizer.h"

namespace actioncache::engine {

using TensorDict = c10::Dict<std::string, at::Tensor>;

absl::Status TorchError(absl::string_view what, const std::exception& e);
at::ScalarType ToTorch(DType d);
DType FromTorch(at::ScalarType t);

// `spec`'s tensor of batch[rows[i]] for each i, as one [rows, ...] tensor
// on `device`.
at::Tensor StackRows(absl::Span<const Observation* const> batch,
                     const std::vector<int>& rows, const TensorSpec& spec,
                     const torch::Device& device);

// "instruction_tokens" int64 [rows, L] and "instruction_mask" bool
// [rows, L] of batch[rows[i]]'s prompts (`prompt` filled in), into `obs`.
absl::Status AddTokens(const Tokenizer& tokenizer, const PromptTemplate& prompt,
                       absl::Span<const Observation* const> batch,
                       const std::vector<int>& rows,
                       const torch::Device& device, TensorDict& obs);

// Checks encode()'s outputs: "key_source" [B, D] among them, all batched
// on dim 0 with `rows` rows.
absl::Status CheckEncoded(const TensorDict& outputs, int64_t rows);

// The outputs of one encode() call over a batch.
// Thread-safety: immutable after construction.
class TorchEncoded final : public EncodedBatch {
 public:
  TorchEncoded(TensorDict outputs, int batch)
      : outputs_(std::move(outputs)), batch_(batch) {}
  int batch_size() const override { return batch_; }
  const TensorDict& outputs() const { return outputs_; }
  std::vector<TensorSpec> Describe() const override;
  absl::StatusOr<std::vector<float>> HostKeySource() const override;
  // Every output at `rows` (all of them unchanged when rows is 0..B-1).
  TensorDict Rows(absl::Span<const int> rows,
                  const torch::Device& device) const;

 private:
  TensorDict outputs_;  // includes "key_source"
  int batch_;
};

// k = R h where h is: on the CPU through KeyProjection::ProjectBatch, on a
// GPU as gathers of the +1 and -1 columns of every row, summed.
// Thread-safety: Project may be called from any thread; the device-side
// column index is built once per projection under a mutex.
class DeviceProjector {
 public:
  explicit DeviceProjector(torch::Device device) : device_(device) {}
  absl::StatusOr<std::vector<float>> Project(const at::Tensor& key_source,
                                             const KeyProjection& projection);

 private:
  const torch::Device device_;
  absl::Mutex mu_;
  const KeyProjection* indexed_ ABSL_GUARDED_BY(mu_) = nullptr;
  at::Tensor plus_index_ ABSL_GUARDED_BY(mu_);
  at::Tensor minus_index_ ABSL_GUARDED_BY(mu_);
};

// What both LibTorch backends do around their model calls: LibTorch
// exceptions become Statuses, calls run in InferenceMode, keys are
// projected where the model runs, and velocity's host floats travel to and
// from the device. A backend supplies EncodeTensors and RunVelocity.
// Thread-safety: as ModelBackend; WarmUp runs once, before sharing.
class TorchBackend : public ModelBackend {
 public:
  TorchBackend(ModelInfo info, torch::Device device,
               std::unique_ptr<Tokenizer> tokenizer, PromptTemplate prompt)
      : info_(std::move(info)),
        device_(device),
        tokenizer_(std::move(tokenizer)),
        prompt_(std::move(prompt)),
        projector_(device) {}

  const ModelInfo& info() const override { return info_; }
  absl::Status WarmUp() { return WarmUpModel(*this, &info_); }
  absl::Status WarmUpThread() override {
    return RunWarmUpCalls(*this, info_, 2);
  }

  absl::StatusOr<std::unique_ptr<EncodedBatch>> Encode(
      absl::Span<const Observation* const> batch) override;
  absl::StatusOr<std::vector<float>> ProjectKeys(
      const EncodedBatch& encoded, const KeyProjection& projection) override;
  absl::Status Velocity(const EncodedBatch& encoded,
                        absl::Span<const int> rows, absl::Span<const float> x,
                        absl::Span<const float> tau,
                        absl::Span<float> v) override;

 protected:
  // encode() over a non-empty batch; may throw.
  virtual absl::StatusOr<std::unique_ptr<EncodedBatch>> EncodeTensors(
      absl::Span<const Observation* const> batch) = 0;
  // velocity(x, tau, cond) on the device; may throw.
  virtual at::Tensor RunVelocity(const at::Tensor& x, const at::Tensor& tau,
                                 const TensorDict& cond) = 0;

  ModelInfo info_;
  const torch::Device device_;
  const std::unique_ptr<Tokenizer> tokenizer_;  // null: instruction strings
  const PromptTemplate prompt_;                  // what tokenizer_ reads

 private:
  DeviceProjector projector_;
};

// Sets the threads of the OpenBLAS LibTorch runs on; a no-op with any
// other BLAS (ModelFileOptions::blas_threads).
void SetBlasThreads(int threads);

}  // namespace actioncache::engine

#endif  // ACTIONCACHE_ENGINE_SRC_TORCH_SUPPORT_H_
