#include "torch_support.h"

#include <dlfcn.h>

#include <algorithm>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "actioncache/common/status_macros.h"

namespace actioncache::engine {

absl::Status TorchError(absl::string_view what, const std::exception& e) {
  std::string msg = e.what();
  if (msg.size() > 2000) msg.resize(2000);
  return absl::InternalError(absl::StrCat(what, ": ", msg));
}

at::ScalarType ToTorch(DType d) {
  switch (d) {
    case DType::kFloat32: return at::kFloat;
    case DType::kFloat16: return at::kHalf;
    case DType::kBFloat16: return at::kBFloat16;
    case DType::kFloat64: return at::kDouble;
    case DType::kUInt8: return at::kByte;
    case DType::kInt32: return at::kInt;
    case DType::kInt64: return at::kLong;
    case DType::kBool: return at::kBool;
  }
  return at::kFloat;
}

DType FromTorch(at::ScalarType t) {
  switch (t) {
    case at::kHalf: return DType::kFloat16;
    case at::kBFloat16: return DType::kBFloat16;
    case at::kDouble: return DType::kFloat64;
    case at::kByte: return DType::kUInt8;
    case at::kInt: return DType::kInt32;
    case at::kLong: return DType::kInt64;
    case at::kBool: return DType::kBool;
    default: return DType::kFloat32;
  }
}

at::Tensor StackRows(absl::Span<const Observation* const> batch,
                     const std::vector<int>& rows, const TensorSpec& spec,
                     const torch::Device& device) {
  std::vector<int64_t> shape = {static_cast<int64_t>(rows.size())};
  shape.insert(shape.end(), spec.shape.begin(), spec.shape.end());
  at::Tensor out = torch::empty(shape, torch::dtype(ToTorch(spec.dtype)));
  const size_t bytes = out.nbytes() / std::max<size_t>(1, rows.size());
  auto* dst = static_cast<char*>(out.data_ptr());
  for (size_t i = 0; i < rows.size(); ++i) {
    const std::string& src = batch[rows[i]]->tensors.at(spec.name).data;
    std::memcpy(dst + i * bytes, src.data(), bytes);
  }
  return out.to(device);
}

absl::Status AddTokens(const Tokenizer& tokenizer, const PromptTemplate& prompt,
                       absl::Span<const Observation* const> batch,
                       const std::vector<int>& rows,
                       const torch::Device& device, TensorDict& obs) {
  const int64_t n = static_cast<int64_t>(rows.size());
  const int64_t length = tokenizer.options().prompt_length;
  at::Tensor ids = torch::empty({n, length}, torch::kLong);
  at::Tensor mask = torch::empty({n, length}, torch::kBool);
  for (int64_t i = 0; i < n; ++i) {
    ASSIGN_OR_RETURN(Prompt p,
                     tokenizer.Tokenize(FormatPrompt(prompt, *batch[rows[i]])));
    std::memcpy(ids[i].data_ptr(), p.ids.data(), length * sizeof(int64_t));
    std::memcpy(mask[i].data_ptr(), p.mask.data(), length);  // bool is 1 byte
  }
  obs.insert("instruction_tokens", ids.to(device));
  obs.insert("instruction_mask", mask.to(device));
  return absl::OkStatus();
}

absl::Status CheckEncoded(const TensorDict& outputs, int64_t rows) {
  if (!outputs.contains("key_source")) {
    return absl::InvalidArgumentError("encode() returned no 'key_source'");
  }
  for (const auto& kv : outputs) {
    if (kv.value().dim() < 1 || kv.value().size(0) != rows) {
      return absl::InvalidArgumentError(absl::StrCat(
          "encode() output '", kv.key(), "' is not batched on dim 0"));
    }
  }
  if (outputs.at("key_source").dim() != 2) {
    return absl::InvalidArgumentError("key_source must be [B, D]");
  }
  return absl::OkStatus();
}

std::vector<TensorSpec> TorchEncoded::Describe() const {
  std::vector<TensorSpec> specs;
  for (const auto& kv : outputs_) {
    const at::Tensor& t = kv.value();
    specs.push_back({kv.key(), FromTorch(t.scalar_type()),
                     {t.sizes().begin(), t.sizes().end()}});
  }
  return specs;
}

absl::StatusOr<std::vector<float>> TorchEncoded::HostKeySource() const {
  try {
    const at::Tensor h =
        outputs_.at("key_source").to(torch::kCPU, torch::kFloat).contiguous();
    return std::vector<float>(h.data_ptr<float>(),
                              h.data_ptr<float>() + h.numel());
  } catch (const std::exception& e) {
    return TorchError("key_source", e);
  }
}

TensorDict TorchEncoded::Rows(absl::Span<const int> rows,
                              const torch::Device& device) const {
  const int64_t n = static_cast<int64_t>(rows.size());
  const bool all_rows = n == batch_ && std::is_sorted(rows.begin(), rows.end()) &&
                        (n == 0 || rows.back() == n - 1);
  if (all_rows) return outputs_;
  const at::Tensor index =
      torch::tensor(std::vector<int64_t>(rows.begin(), rows.end()), torch::kLong)
          .to(device);
  TensorDict picked;
  for (const auto& kv : outputs_) {
    picked.insert(kv.key(), kv.value().index_select(0, index));
  }
  return picked;
}

absl::StatusOr<std::vector<float>> DeviceProjector::Project(
    const at::Tensor& key_source, const KeyProjection& projection) {
  at::Tensor h = key_source.to(torch::kFloat);
  const int64_t D = projection.params().source_dim;
  const int d = projection.params().key_dim;
  if (h.size(1) != D) {
    return absl::FailedPreconditionError(absl::StrCat(
        "key_source has D = ", h.size(1), ", projection expects ", D));
  }
  const int64_t b = h.size(0);
  std::vector<float> keys(b * d);
  if (device_.is_cpu()) {
    h = h.contiguous();
    projection.ProjectBatch(h.data_ptr<float>(), static_cast<int>(b),
                            keys.data());
    return keys;
  }
  absl::MutexLock lock(&mu_);
  if (indexed_ != &projection) {
    std::vector<int64_t> plus_all, minus_all;
    std::vector<int32_t> plus, minus;
    for (int r = 0; r < d; ++r) {
      projection.RowColumns(r, &plus, &minus);
      plus_all.insert(plus_all.end(), plus.begin(), plus.end());
      minus_all.insert(minus_all.end(), minus.begin(), minus.end());
    }
    plus_index_ = torch::tensor(plus_all, torch::kLong).to(device_);
    minus_index_ = torch::tensor(minus_all, torch::kLong).to(device_);
    indexed_ = &projection;
  }
  const at::Tensor k =
      (h.index_select(1, plus_index_).view({b, d, -1}).sum(2) -
       h.index_select(1, minus_index_).view({b, d, -1}).sum(2))
          .to(torch::kCPU)
          .contiguous();
  std::memcpy(keys.data(), k.data_ptr<float>(), keys.size() * sizeof(float));
  return keys;
}

absl::StatusOr<std::unique_ptr<EncodedBatch>> TorchBackend::Encode(
    absl::Span<const Observation* const> batch) {
  if (batch.empty()) return absl::InvalidArgumentError("empty batch");
  try {
    c10::InferenceMode guard;
    return EncodeTensors(batch);
  } catch (const std::exception& e) {
    return TorchError("encode failed", e);
  }
}

absl::StatusOr<std::vector<float>> TorchBackend::ProjectKeys(
    const EncodedBatch& encoded, const KeyProjection& projection) {
  try {
    c10::InferenceMode guard;
    return projector_.Project(
        static_cast<const TorchEncoded&>(encoded).outputs().at("key_source"),
        projection);
  } catch (const std::exception& e) {
    return TorchError("key projection failed", e);
  }
}

absl::Status TorchBackend::Velocity(const EncodedBatch& encoded,
                                    absl::Span<const int> rows,
                                    absl::Span<const float> x,
                                    absl::Span<const float> tau,
                                    absl::Span<float> v) {
  const int64_t n = static_cast<int64_t>(rows.size());
  if (static_cast<int64_t>(x.size()) != n * info_.chunk_size() ||
      v.size() != x.size() || static_cast<int64_t>(tau.size()) != n) {
    return absl::InvalidArgumentError("velocity: x, tau and v sizes disagree");
  }
  try {
    c10::InferenceMode guard;
    const TensorDict cond =
        static_cast<const TorchEncoded&>(encoded).Rows(rows, device_);
    const at::Tensor xt =
        torch::from_blob(const_cast<float*>(x.data()),
                         {n, info_.action_horizon, info_.action_dim},
                         torch::kFloat)
            .to(device_);
    const at::Tensor tt =
        torch::from_blob(const_cast<float*>(tau.data()), {n}, torch::kFloat)
            .to(device_);
    const at::Tensor out = RunVelocity(xt, tt, cond);
    if (out.sizes() != xt.sizes()) {
      return absl::InvalidArgumentError("velocity() output must be [B, H, A]");
    }
    const at::Tensor host = out.to(torch::kCPU, torch::kFloat).contiguous();
    std::memcpy(v.data(), host.data_ptr<float>(), v.size() * sizeof(float));
    return absl::OkStatus();
  } catch (const std::exception& e) {
    return TorchError("velocity failed", e);
  }
}

void SetBlasThreads(int threads) {
  using SetThreads = void (*)(int);
  if (auto set = reinterpret_cast<SetThreads>(
          dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) {
    set(threads);
  }
}

}  // namespace actioncache::engine
