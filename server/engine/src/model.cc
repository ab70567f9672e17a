#include "actioncache/engine/model.h"

#include <cmath>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace actioncache::engine {
namespace {

constexpr size_t kMaxInstructionBytes = 4096;

struct DTypeRow {
  DType dtype;
  const char* name;
  size_t size;
};

constexpr DTypeRow kDTypes[] = {
    {DType::kFloat32, "float32", 4}, {DType::kFloat16, "float16", 2},
    {DType::kBFloat16, "bfloat16", 2}, {DType::kFloat64, "float64", 8},
    {DType::kUInt8, "uint8", 1},     {DType::kInt32, "int32", 4},
    {DType::kInt64, "int64", 8},     {DType::kBool, "bool", 1}};

template <typename T>
bool AllFinite(const std::string& data) {
  const size_t n = data.size() / sizeof(T);
  for (size_t i = 0; i < n; ++i) {
    T v;
    std::memcpy(&v, data.data() + i * sizeof(T), sizeof(T));
    if (!std::isfinite(v)) return false;
  }
  return true;
}

// fp16 and bf16: a value is NaN or Inf iff its exponent bits are all ones.
bool AllFinite16(const std::string& data, uint16_t exponent_mask) {
  for (size_t i = 0; i + 1 < data.size(); i += 2) {
    uint16_t v;
    std::memcpy(&v, data.data() + i, 2);
    if ((v & exponent_mask) == exponent_mask) return false;
  }
  return true;
}

bool Finite(const HostTensor& t) {
  switch (t.dtype) {
    case DType::kFloat32: return AllFinite<float>(t.data);
    case DType::kFloat64: return AllFinite<double>(t.data);
    case DType::kFloat16: return AllFinite16(t.data, 0x7C00);
    case DType::kBFloat16: return AllFinite16(t.data, 0x7F80);
    default: return true;
  }
}

absl::Status CheckOne(const TensorSpec& spec, const HostTensor& t) {
  if (t.dtype != spec.dtype) {
    return absl::InvalidArgumentError(
        absl::StrCat("observation '", spec.name, "' must be ",
                     DTypeName(spec.dtype), ", got ", DTypeName(t.dtype)));
  }
  if (t.shape != spec.shape) {
    return absl::InvalidArgumentError(absl::StrCat(
        "observation '", spec.name, "' must have shape [",
        absl::StrJoin(spec.shape, ", "), "], got [",
        absl::StrJoin(t.shape, ", "), "]"));
  }
  size_t n = DTypeSize(t.dtype);
  for (int64_t dim : t.shape) n *= static_cast<size_t>(dim);
  if (t.data.size() != n) {
    return absl::InvalidArgumentError(
        absl::StrCat("observation '", spec.name, "' needs ", n,
                     " bytes, got ", t.data.size()));
  }
  if (!Finite(t)) {
    return absl::InvalidArgumentError(
        absl::StrCat("observation '", spec.name, "' has NaN or Inf"));
  }
  return absl::OkStatus();
}

}  // namespace

size_t DTypeSize(DType dtype) {
  for (const DTypeRow& r : kDTypes) {
    if (r.dtype == dtype) return r.size;
  }
  return 0;
}

absl::string_view DTypeName(DType dtype) {
  for (const DTypeRow& r : kDTypes) {
    if (r.dtype == dtype) return r.name;
  }
  return "unknown";
}

absl::StatusOr<DType> ParseDType(absl::string_view name) {
  for (const DTypeRow& r : kDTypes) {
    if (name == r.name) return r.dtype;
  }
  return absl::InvalidArgumentError(absl::StrCat("unknown dtype '", name, "'"));
}

bool TensorSpec::is_image() const {
  return dtype == DType::kUInt8 && shape.size() == 3 && shape[2] == 3;
}

std::vector<float> RobotActions(const ModelInfo& info,
                                absl::Span<const float> chunk) {
  const int a = info.action_dim, out = info.robot_action_dim();
  const bool mapped = !info.action_scale.empty();
  if (out == a && !mapped) return std::vector<float>(chunk.begin(), chunk.end());
  std::vector<float> actions;
  actions.reserve(info.robot_chunk_size());
  for (int h = 0; h < info.action_horizon; ++h) {
    for (int j = 0; j < out; ++j) {
      const float x = chunk[h * a + j];
      actions.push_back(mapped ? info.action_offset[j] + info.action_scale[j] * x
                               : x);
    }
  }
  return actions;
}

absl::Status ValidateActionMap(const ModelInfo& info) {
  if (info.action_scale.empty() && info.action_offset.empty()) {
    return absl::OkStatus();
  }
  const size_t n = info.robot_action_dim();
  if (info.action_scale.size() != n || info.action_offset.size() != n) {
    return absl::InvalidArgumentError(absl::StrCat(
        "action_scale and action_offset need ", n, " values each (the "
        "robot's action width), got ", info.action_scale.size(), " and ",
        info.action_offset.size()));
  }
  for (size_t j = 0; j < n; ++j) {
    if (!std::isfinite(info.action_scale[j]) || info.action_scale[j] == 0 ||
        !std::isfinite(info.action_offset[j])) {
      return absl::InvalidArgumentError(
          "action_scale must be finite and non-zero, action_offset finite");
    }
  }
  return absl::OkStatus();
}

absl::Status ValidateObservation(const ModelInfo& info,
                                 const Observation& obs) {
  if (obs.instruction.size() > kMaxInstructionBytes) {
    return absl::InvalidArgumentError("instruction is longer than 4096 bytes");
  }
  for (const TensorSpec& spec : info.observation_spec) {
    auto it = obs.tensors.find(spec.name);
    if (it == obs.tensors.end()) {
      return absl::InvalidArgumentError(
          absl::StrCat("observation is missing '", spec.name, "'"));
    }
    if (absl::Status s = CheckOne(spec, it->second); !s.ok()) return s;
  }
  if (obs.tensors.size() != info.observation_spec.size()) {
    for (const auto& [name, t] : obs.tensors) {
      bool known = false;
      for (const TensorSpec& spec : info.observation_spec) {
        known |= spec.name == name;
      }
      if (!known) {
        return absl::InvalidArgumentError(
            absl::StrCat("observation has unexpected key '", name, "'"));
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace actioncache::engine
