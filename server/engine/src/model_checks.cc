// WarmUpModel: the load-time warm-up and contract checks any backend runs.
#include <algorithm>
#include <cstring>
#include <set>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/engine/model.h"

namespace actioncache::engine {
namespace {

// LibTorch 1.13's legacy graph executor ran this project's reference VLA
// fast from the third call of a method (encode: 195, 42, then 4 ms); the
// probes of KeyIgnores add calls of encode after these.
constexpr int kWarmUpRounds = 2;
constexpr absl::string_view kKvPrefix = "kv.";
constexpr absl::string_view kPadMask = "prefix_pad_mask";

Observation ZeroObservation(const ModelInfo& info) {
  Observation zero;
  for (const TensorSpec& spec : info.observation_spec) {
    HostTensor t{spec.dtype, spec.shape, {}};
    size_t n = DTypeSize(spec.dtype);
    for (int64_t dim : spec.shape) n *= dim;
    t.data.assign(n, '\0');
    zero.tensors[spec.name] = std::move(t);
  }
  return zero;
}

// Sets every element of a float32 or float64 tensor to 1; false for other
// dtypes.
bool FillOnes(HostTensor& t) {
  if (t.dtype == DType::kFloat32) {
    const float one = 1.0f;
    for (size_t at = 0; at < t.data.size(); at += 4) {
      std::memcpy(&t.data[at], &one, 4);
    }
    return true;
  }
  if (t.dtype == DType::kFloat64) {
    const double one = 1.0;
    for (size_t at = 0; at < t.data.size(); at += 8) {
      std::memcpy(&t.data[at], &one, 8);
    }
    return true;
  }
  return false;
}

absl::Status CheckKvConvention(const std::vector<TensorSpec>& outputs) {
  std::set<std::string> kv;
  const TensorSpec* mask = nullptr;
  for (const TensorSpec& o : outputs) {
    if (absl::StartsWith(o.name, kKvPrefix)) kv.insert(o.name);
    if (o.name == kPadMask) mask = &o;
  }
  if (kv.empty()) return absl::OkStatus();
  if (!mask || mask->dtype != DType::kBool || mask->shape.size() != 2) {
    return absl::InvalidArgumentError(absl::StrCat(
        "encode() returns a KV cache (", *kv.begin(), ", ...) without '",
        kPadMask, "' (bool [B, L])"));
  }
  const int64_t length = mask->shape[1];
  const size_t layers = kv.size() / 2;
  for (size_t i = 0; i < std::max<size_t>(layers, 1); ++i) {
    for (const char* part : {"k", "v"}) {
      if (!kv.count(absl::StrCat(kKvPrefix, i, ".", part))) {
        return absl::InvalidArgumentError(absl::StrCat(
            "KV tensors must be kv.<i>.k and kv.<i>.v for i = 0..n-1; got ",
            absl::StrJoin(kv, ", ")));
      }
    }
  }
  if (kv.size() != 2 * layers) {
    return absl::InvalidArgumentError("KV tensors must come in k/v pairs");
  }
  for (const TensorSpec& o : outputs) {
    if (!kv.count(o.name)) continue;
    if (o.shape.size() != 4 || o.shape[2] != length) {
      return absl::InvalidArgumentError(absl::StrCat(
          "'", o.name, "' must be [B, heads, L = ", length, ", head_dim]"));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<float>> KeyOf(ModelBackend& model,
                                         const Observation& obs) {
  const Observation* batch[] = {&obs};
  ASSIGN_OR_RETURN(std::unique_ptr<EncodedBatch> e, model.Encode(batch));
  return e->HostKeySource();
}

// The non-image float inputs key_source does not move with.
absl::StatusOr<std::vector<std::string>> KeyIgnores(
    ModelBackend& model, const ModelInfo& info, const Observation& zero,
    const std::vector<float>& zero_key) {
  std::vector<std::string> ignores;
  for (const TensorSpec& spec : info.observation_spec) {
    if (spec.is_image()) continue;
    Observation probe = zero;
    if (!FillOnes(probe.tensors.at(spec.name))) continue;
    ASSIGN_OR_RETURN(std::vector<float> key, KeyOf(model, probe));
    if (key == zero_key) ignores.push_back(spec.name);
  }
  return ignores;
}

// `rounds` (>= 1) encode and velocity calls on `zero`; the last encode's
// outputs.
absl::StatusOr<std::unique_ptr<EncodedBatch>> Rounds(ModelBackend& model,
                                                     const ModelInfo& info,
                                                     const Observation& zero,
                                                     int rounds) {
  const Observation* batch[] = {&zero};
  std::vector<float> x(info.chunk_size(), 0.0f), v(x.size());
  const int rows[] = {0};
  const float tau[] = {0.0f};
  std::unique_ptr<EncodedBatch> e;
  for (int round = 0; round < rounds; ++round) {
    ASSIGN_OR_RETURN(e, model.Encode(batch));
    RETURN_IF_ERROR(model.Velocity(*e, rows, x, tau, absl::MakeSpan(v)));
  }
  return e;
}

}  // namespace

absl::Status RunWarmUpCalls(ModelBackend& model, const ModelInfo& info,
                            int rounds) {
  if (rounds < 1) return absl::OkStatus();
  return Rounds(model, info, ZeroObservation(info), rounds).status();
}

absl::Status WarmUpModel(ModelBackend& model, ModelInfo* info) {
  const Observation zero = ZeroObservation(*info);
  ASSIGN_OR_RETURN(std::unique_ptr<EncodedBatch> e,
                   Rounds(model, *info, zero, kWarmUpRounds));
  const std::vector<TensorSpec> outputs = e->Describe();
  for (const TensorSpec& o : outputs) {
    if (o.name == "key_source" && o.shape.size() == 2) {
      info->key_source_dim = o.shape[1];
    }
  }
  RETURN_IF_ERROR(CheckKvConvention(outputs));
  absl::StatusOr<std::vector<float>> zero_key = e->HostKeySource();
  if (absl::IsUnimplemented(zero_key.status())) return absl::OkStatus();
  RETURN_IF_ERROR(zero_key.status());
  ASSIGN_OR_RETURN(info->key_ignores,
                   KeyIgnores(model, *info, zero, *zero_key));
  if (info->state_in_key.value_or(false) && !info->key_ignores.empty()) {
    return absl::FailedPreconditionError(absl::StrCat(
        "the model declares state_in_key, but its key_source does not "
        "depend on ", absl::StrJoin(info->key_ignores, ", ")));
  }
  return absl::OkStatus();
}

}  // namespace actioncache::engine
