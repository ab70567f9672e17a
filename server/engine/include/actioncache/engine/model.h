// The model contract (DESIGN section 3) as the engine sees it, with no
// LibTorch types: observations as host tensors, the model's metadata, and
// the ModelBackend interface a TorchScript file (or a fake in tests) is
// served through.
//
//   ASSIGN_OR_RETURN(auto model, LoadTorchScriptModel(options));
//   RETURN_IF_ERROR(ValidateObservation(model->info(), obs));
//   ASSIGN_OR_RETURN(auto encoded, model->Encode({&obs}));
//   ASSIGN_OR_RETURN(auto keys, model->ProjectKeys(*encoded, projection));
//   RETURN_IF_ERROR(model->Velocity(*encoded, rows, x, tau, v));
#ifndef ACTIONCACHE_ENGINE_MODEL_H_
#define ACTIONCACHE_ENGINE_MODEL_H_

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/synchronization/notification.h"
#include "absl/types/span.h"
#include "actioncache/engine/flow_sampler.h"
#include "actioncache/engine/key_projection.h"

namespace actioncache::engine {

enum class DType { kFloat32, kFloat16, kBFloat16, kFloat64, kUInt8, kInt32,
                   kInt64, kBool };

size_t DTypeSize(DType dtype);
absl::string_view DTypeName(DType dtype);  // "float32", "uint8", ...
absl::StatusOr<DType> ParseDType(absl::string_view name);

// One named model input, without the batch dimension.
struct TensorSpec {
  std::string name;
  DType dtype = DType::kFloat32;
  std::vector<int64_t> shape;
  // uint8 [H, W, 3]: a camera image (may arrive as JPEG).
  bool is_image() const;
};

struct ModelInfo {
  std::string model_name;
  int action_horizon = 0;  // H
  // A, the width velocity() integrates at and the cache stores; a real
  // VLA pads the robot's actions to it (pi0: 32).
  int action_dim = 0;
  // The robot's width: answers carry the first output_action_dim of the A
  // columns of each step (pi0 on an SO-101: 6 of 32); 0 means A.
  int output_action_dim = 0;
  // An affine map of the robot's actions, per column: an answer carries
  // action_offset + action_scale * x (a policy's action unnormalization,
  // e.g. LeRobot's mean/std or quantile statistics), while the sampler and
  // the cache work in the model's space. Empty: identity. Otherwise
  // robot_action_dim() values each.
  std::vector<float> action_scale, action_offset;
  int num_steps = 0;       // N, the full NFE
  TimeConvention time_convention = TimeConvention::kNoiseAt0;
  std::vector<TensorSpec> observation_spec;
  int64_t key_source_dim = 0;  // D, measured by a warm-up encode
  std::string device;          // "cpu" or "cuda:N"
  // WeightsDigest of the parameters and buffers (part of the key space);
  // empty for a backend without weights.
  std::string weights_digest;
  // Token models (tokenizer.h): L, the ids each instruction becomes; 0 for
  // models that read the instruction string.
  int prompt_length = 0;
  // The model's state_in_key attribute: its key_source depends on every
  // non-image input (checked at load). Unset when the model says nothing.
  std::optional<bool> state_in_key;
  // Non-image inputs the warm-up found key_source not to depend on: poses
  // that differ only there get the same key and may hit each other.
  std::vector<std::string> key_ignores;

  int chunk_size() const { return action_horizon * action_dim; }
  int robot_action_dim() const {
    return output_action_dim > 0 ? output_action_dim : action_dim;
  }
  int robot_chunk_size() const { return action_horizon * robot_action_dim(); }
};

// A host tensor: little-endian, row-major bytes.
struct HostTensor {
  DType dtype = DType::kFloat32;
  std::vector<int64_t> shape;
  std::string data;
};

struct Observation {
  std::map<std::string, HostTensor> tensors;
  std::string instruction;
};

// The robot's actions (H x robot_action_dim) of a chunk of H x A: the
// first robot_action_dim columns of each step, through action_scale and
// action_offset where the model sets them.
std::vector<float> RobotActions(const ModelInfo& info,
                                absl::Span<const float> chunk);

// INVALID_ARGUMENT unless action_scale and action_offset are empty or
// hold robot_action_dim() finite values each (scale non-zero).
absl::Status ValidateActionMap(const ModelInfo& info);

// INVALID_ARGUMENT unless `obs` has exactly the spec's names, each with
// its dtype, shape and byte count, floating-point values all finite, and
// an instruction of at most 4,096 bytes.
absl::Status ValidateObservation(const ModelInfo& info, const Observation& obs);

// encode() outputs for a batch, kept wherever the model runs (on the GPU
// for a CUDA model). Owned by the caller; used with the backend that made it.
class EncodedBatch {
 public:
  virtual ~EncodedBatch() = default;
  virtual int batch_size() const = 0;
  // Every output's name, dtype and shape (batch dim first), for the checks
  // at load (WarmUpModel); empty where a backend cannot say.
  virtual std::vector<TensorSpec> Describe() const { return {}; }
  // key_source on the host, batch x D floats; UNIMPLEMENTED by default.
  virtual absl::StatusOr<std::vector<float>> HostKeySource() const {
    return absl::UnimplementedError("no host key_source");
  }
};

// Thread-safety: implementations serialise their own calls; Encode,
// ProjectKeys and Velocity may be called from any thread.
class ModelBackend {
 public:
  virtual ~ModelBackend() = default;
  virtual const ModelInfo& info() const = 0;

  // encode(obs, instruction) over a batch of validated observations.
  virtual absl::StatusOr<std::unique_ptr<EncodedBatch>> Encode(
      absl::Span<const Observation* const> batch) = 0;
  // k = R h for every row's key_source, where the model runs; returns
  // batch x d floats on the host.
  virtual absl::StatusOr<std::vector<float>> ProjectKeys(
      const EncodedBatch& encoded, const KeyProjection& projection) = 0;
  // velocity(x, tau, cond[rows]): x and v hold rows.size() chunks.
  virtual absl::Status Velocity(const EncodedBatch& encoded,
                                absl::Span<const int> rows,
                                absl::Span<const float> x,
                                absl::Span<const float> tau,
                                absl::Span<float> v) = 0;
  // Called while the engine waits on the cache before a batch's first
  // Velocity call: keeps what velocity reads (the action head's weights)
  // in the processor's caches, which the encoder and the wait push them
  // out of, until `done` is notified. No-op by default (a GPU's weights
  // stay where they are).
  virtual void PrefetchHead(const absl::Notification& done) { (void)done; }
  // Called on a thread that will call Encode and Velocity, before its
  // first call (the engine's worker): pays per-thread start-up (an OpenMP
  // team, BLAS buffers) there rather than in a robot's first Predict.
  // No-op by default.
  virtual absl::Status WarmUpThread() { return absl::OkStatus(); }
};

// What a backend runs once at load, on zero inputs, before serving:
//  - encode() and velocity() twice each (TorchScript runs a method slowly
//    for its first calls; a robot's first Predict should not pay for
//    them);
//  - D, from key_source, into info->key_source_dim;
//  - the KV convention: "kv.<i>.k" / "kv.<i>.v" [B, heads, L, dim] for
//    i = 0..n-1 come with "prefix_pad_mask" bool [B, L];
//  - which non-image float inputs key_source depends on (each set to 1 in
//    turn): the others go to info->key_ignores. FAILED_PRECONDITION when
//    the model declares state_in_key and the key ignores one of them.
absl::Status WarmUpModel(ModelBackend& model, ModelInfo* info);

// `rounds` encode() and velocity() calls on zero inputs of `info`'s spec.
absl::Status RunWarmUpCalls(ModelBackend& model, const ModelInfo& info,
                            int rounds);

}  // namespace actioncache::engine

#endif  // ACTIONCACHE_ENGINE_MODEL_H_
