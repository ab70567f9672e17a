// The only engine file that includes LibTorch. Every entry point catches
// c10::Error (and std::exception) and returns a Status.
#include "actioncache/engine/torchscript_backend.h"

#include <ATen/Parallel.h>
#include <dlfcn.h>
#include <torch/script.h>

#include <algorithm>
#include <atomic>
#include <map>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/synchronization/mutex.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/engine/tokenizer.h"
#include "torchscript_metadata.h"

namespace actioncache::engine {
namespace {

using TensorDict = c10::Dict<std::string, at::Tensor>;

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

class TorchEncoded final : public EncodedBatch {
 public:
  TorchEncoded(TensorDict outputs, int batch)
      : outputs_(std::move(outputs)), batch_(batch) {}
  int batch_size() const override { return batch_; }
  const TensorDict& outputs() const { return outputs_; }

  std::vector<TensorSpec> Describe() const override {
    std::vector<TensorSpec> specs;
    for (const auto& kv : outputs_) {
      const at::Tensor& t = kv.value();
      specs.push_back({kv.key(), FromTorch(t.scalar_type()),
                       {t.sizes().begin(), t.sizes().end()}});
    }
    return specs;
  }

  absl::StatusOr<std::vector<float>> HostKeySource() const override {
    try {
      const at::Tensor h =
          outputs_.at("key_source").to(torch::kCPU, torch::kFloat).contiguous();
      return std::vector<float>(h.data_ptr<float>(),
                                h.data_ptr<float>() + h.numel());
    } catch (const std::exception& e) {
      return TorchError("key_source", e);
    }
  }

 private:
  TensorDict outputs_;  // includes "key_source"
  int batch_;
};

// Thread-safety: the module is only read after loading; TorchScript
// methods are reentrant for inference, so calls may run concurrently.
// The device-side projection index is built once under projection_mu_.
class TorchScriptBackend final : public ModelBackend {
 public:
  TorchScriptBackend(torch::jit::Module module, ModelInfo info,
                     torch::Device device, std::unique_ptr<Tokenizer> tokenizer)
      : module_(std::move(module)),
        info_(std::move(info)),
        device_(device),
        tokenizer_(std::move(tokenizer)) {
    for (const at::Tensor& p : module_.parameters()) {
      if (!p.is_cpu() || !p.is_contiguous()) continue;
      weights_.emplace_back(static_cast<const unsigned char*>(p.data_ptr()),
                            p.nbytes());
    }
  }

  const ModelInfo& info() const override { return info_; }

  absl::Status WarmUp();

  absl::StatusOr<std::unique_ptr<EncodedBatch>> Encode(
      absl::Span<const Observation* const> batch) override {
    try {
      c10::InferenceMode guard;
      return EncodeImpl(batch);
    } catch (const std::exception& e) {
      return TorchError("encode failed", e);
    }
  }

  absl::StatusOr<std::vector<float>> ProjectKeys(
      const EncodedBatch& encoded, const KeyProjection& projection) override {
    try {
      c10::InferenceMode guard;
      return ProjectImpl(static_cast<const TorchEncoded&>(encoded), projection);
    } catch (const std::exception& e) {
      return TorchError("key projection failed", e);
    }
  }

  absl::Status Velocity(const EncodedBatch& encoded,
                        absl::Span<const int> rows, absl::Span<const float> x,
                        absl::Span<const float> tau,
                        absl::Span<float> v) override {
    try {
      c10::InferenceMode guard;
      return VelocityImpl(static_cast<const TorchEncoded&>(encoded), rows, x,
                          tau, v);
    } catch (const std::exception& e) {
      return TorchError("velocity failed", e);
    }
  }

  // Reads one byte of every cache line of the parameters (those on the
  // CPU), over and over, until `done`; checks it every 64 KB.
  void PrefetchHead(const absl::Notification& done) override {
    if (weights_.empty()) return;
    unsigned char sum = 0;
    for (;;) {
      for (const auto& [data, bytes] : weights_) {
        for (size_t at = 0; at < bytes; at += 64) {
          sum += data[at];
          if (at % 65536 == 0 && done.HasBeenNotified()) {
            prefetched_.store(sum, std::memory_order_relaxed);
            return;
          }
        }
      }
    }
  }

 private:
  at::Tensor Stack(absl::Span<const Observation* const> batch,
                   const std::vector<int>& rows, const TensorSpec& spec) const;
  absl::StatusOr<TensorDict> EncodeGroup(
      absl::Span<const Observation* const> batch, const std::vector<int>& rows);
  absl::StatusOr<std::unique_ptr<EncodedBatch>> EncodeImpl(
      absl::Span<const Observation* const> batch);
  absl::StatusOr<std::vector<float>> ProjectImpl(
      const TorchEncoded& encoded, const KeyProjection& projection);
  absl::Status VelocityImpl(const TorchEncoded& encoded,
                            absl::Span<const int> rows,
                            absl::Span<const float> x,
                            absl::Span<const float> tau, absl::Span<float> v);

  // "instruction_tokens" and "instruction_mask" of `rows` (tokenizer_).
  absl::Status AddTokens(absl::Span<const Observation* const> batch,
                         const std::vector<int>& rows, TensorDict& obs) const;

  torch::jit::Module module_;
  ModelInfo info_;
  const torch::Device device_;
  const std::unique_ptr<Tokenizer> tokenizer_;  // null: instruction strings
  // The parameters' memory where it is on the CPU, for PrefetchHead.
  std::vector<std::pair<const unsigned char*, size_t>> weights_;
  std::atomic<unsigned char> prefetched_{0};

  absl::Mutex projection_mu_;
  const KeyProjection* indexed_ ABSL_GUARDED_BY(projection_mu_) = nullptr;
  at::Tensor plus_index_ ABSL_GUARDED_BY(projection_mu_);
  at::Tensor minus_index_ ABSL_GUARDED_BY(projection_mu_);
};

at::Tensor TorchScriptBackend::Stack(absl::Span<const Observation* const> batch,
                                     const std::vector<int>& rows,
                                     const TensorSpec& spec) const {
  std::vector<int64_t> shape = {static_cast<int64_t>(rows.size())};
  shape.insert(shape.end(), spec.shape.begin(), spec.shape.end());
  at::Tensor out = torch::empty(shape, torch::dtype(ToTorch(spec.dtype)));
  const size_t bytes = out.nbytes() / std::max<size_t>(1, rows.size());
  auto* dst = static_cast<char*>(out.data_ptr());
  for (size_t i = 0; i < rows.size(); ++i) {
    const std::string& src = batch[rows[i]]->tensors.at(spec.name).data;
    std::memcpy(dst + i * bytes, src.data(), bytes);
  }
  return out.to(device_);
}

absl::Status TorchScriptBackend::AddTokens(
    absl::Span<const Observation* const> batch, const std::vector<int>& rows,
    TensorDict& obs) const {
  const int64_t n = static_cast<int64_t>(rows.size());
  const int64_t length = tokenizer_->options().prompt_length;
  at::Tensor ids = torch::empty({n, length}, torch::kLong);
  at::Tensor mask = torch::empty({n, length}, torch::kBool);
  for (int64_t i = 0; i < n; ++i) {
    ASSIGN_OR_RETURN(Prompt p, tokenizer_->Tokenize(batch[rows[i]]->instruction));
    std::memcpy(ids[i].data_ptr(), p.ids.data(), length * sizeof(int64_t));
    std::memcpy(mask[i].data_ptr(), p.mask.data(), length);  // bool is 1 byte
  }
  obs.insert("instruction_tokens", ids.to(device_));
  obs.insert("instruction_mask", mask.to(device_));
  return absl::OkStatus();
}

// One encode() call for rows sharing an instruction (all rows, for a
// token model).
absl::StatusOr<TensorDict> TorchScriptBackend::EncodeGroup(
    absl::Span<const Observation* const> batch, const std::vector<int>& rows) {
  TensorDict obs;
  for (const TensorSpec& spec : info_.observation_spec) {
    obs.insert(spec.name, Stack(batch, rows, spec));
  }
  if (tokenizer_) RETURN_IF_ERROR(AddTokens(batch, rows, obs));
  // A token model reads the ids; its rows may have different instructions.
  c10::IValue out = module_.get_method("encode")(
      {obs, tokenizer_ ? std::string() : batch[rows[0]]->instruction});
  TensorDict dict = c10::impl::toTypedDict<std::string, at::Tensor>(
      out.toGenericDict());
  if (!dict.contains("key_source")) {
    return absl::InvalidArgumentError("encode() returned no 'key_source'");
  }
  for (const auto& kv : dict) {
    if (kv.value().dim() < 1 ||
        kv.value().size(0) != static_cast<int64_t>(rows.size())) {
      return absl::InvalidArgumentError(absl::StrCat(
          "encode() output '", kv.key(), "' is not batched on dim 0"));
    }
  }
  if (dict.at("key_source").dim() != 2) {
    return absl::InvalidArgumentError("key_source must be [B, D]");
  }
  return dict;
}

absl::StatusOr<std::unique_ptr<EncodedBatch>> TorchScriptBackend::EncodeImpl(
    absl::Span<const Observation* const> batch) {
  if (batch.empty()) return absl::InvalidArgumentError("empty batch");
  // String models take one instruction per call: group rows by it.
  std::map<std::string, std::vector<int>> groups;
  for (size_t i = 0; i < batch.size(); ++i) {
    groups[tokenizer_ ? "" : batch[i]->instruction].push_back(
        static_cast<int>(i));
  }
  std::vector<TensorDict> parts;
  std::vector<int64_t> order;
  for (const auto& [instruction, rows] : groups) {
    ASSIGN_OR_RETURN(TensorDict part, EncodeGroup(batch, rows));
    parts.push_back(std::move(part));
    order.insert(order.end(), rows.begin(), rows.end());
  }
  if (parts.size() == 1) {
    return std::make_unique<TorchEncoded>(std::move(parts[0]),
                                          static_cast<int>(batch.size()));
  }
  // Concatenate the groups, then undo the grouping permutation.
  std::vector<int64_t> inverse(order.size());
  for (size_t i = 0; i < order.size(); ++i) inverse[order[i]] = i;
  const at::Tensor index =
      torch::tensor(inverse, torch::kLong).to(device_);
  TensorDict merged;
  for (const auto& kv : parts[0]) {
    std::vector<at::Tensor> pieces;
    for (const TensorDict& p : parts) pieces.push_back(p.at(kv.key()));
    merged.insert(kv.key(), torch::cat(pieces, 0).index_select(0, index));
  }
  return std::make_unique<TorchEncoded>(std::move(merged),
                                        static_cast<int>(batch.size()));
}

absl::StatusOr<std::vector<float>> TorchScriptBackend::ProjectImpl(
    const TorchEncoded& encoded, const KeyProjection& projection) {
  at::Tensor h = encoded.outputs().at("key_source").to(torch::kFloat);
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
  // On the GPU: gather the +1 and -1 columns of every row and sum them.
  absl::MutexLock lock(&projection_mu_);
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

absl::Status TorchScriptBackend::VelocityImpl(const TorchEncoded& encoded,
                                              absl::Span<const int> rows,
                                              absl::Span<const float> x,
                                              absl::Span<const float> tau,
                                              absl::Span<float> v) {
  const int64_t n = static_cast<int64_t>(rows.size());
  const int64_t h = info_.action_horizon, a = info_.action_dim;
  if (static_cast<int64_t>(x.size()) != n * h * a || v.size() != x.size() ||
      static_cast<int64_t>(tau.size()) != n) {
    return absl::InvalidArgumentError("velocity: x, tau and v sizes disagree");
  }
  const bool all_rows = n == encoded.batch_size() &&
                        std::is_sorted(rows.begin(), rows.end()) &&
                        (n == 0 || rows.back() == n - 1);
  TensorDict cond;
  const at::Tensor index =
      torch::tensor(std::vector<int64_t>(rows.begin(), rows.end()),
                    torch::kLong)
          .to(device_);
  for (const auto& kv : encoded.outputs()) {
    cond.insert(kv.key(), all_rows ? kv.value()
                                   : kv.value().index_select(0, index));
  }
  const at::Tensor xt =
      torch::from_blob(const_cast<float*>(x.data()), {n, h, a}, torch::kFloat)
          .to(device_);
  const at::Tensor tt =
      torch::from_blob(const_cast<float*>(tau.data()), {n}, torch::kFloat)
          .to(device_);
  at::Tensor out = module_.get_method("velocity")({xt, tt, cond}).toTensor();
  if (out.sizes() != xt.sizes()) {
    return absl::InvalidArgumentError("velocity() output must be [B, H, A]");
  }
  out = out.to(torch::kCPU, torch::kFloat).contiguous();
  std::memcpy(v.data(), out.data_ptr<float>(), v.size() * sizeof(float));
  return absl::OkStatus();
}

absl::Status TorchScriptBackend::WarmUp() {
  return WarmUpModel(*this, &info_);
}

// Sets the threads of the OpenBLAS LibTorch runs on (TorchScriptOptions::
// blas_threads); a no-op with any other BLAS.
void SetBlasThreads(int threads) {
  using SetThreads = void (*)(int);
  if (auto set = reinterpret_cast<SetThreads>(
          dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) {
    set(threads);
  }
}

}  // namespace

absl::StatusOr<std::unique_ptr<ModelBackend>> LoadTorchScriptModel(
    const TorchScriptOptions& options) {
  std::unique_ptr<TorchScriptBackend> backend;
  try {
    if (options.threads > 0) at::set_num_threads(options.threads);
    if (options.blas_threads > 0) SetBlasThreads(options.blas_threads);
    const torch::Device device(options.device);
    torch::jit::Module module = torch::jit::load(options.path, device);
    module.eval();
    ASSIGN_OR_RETURN(ModelInfo info, ReadInfo(module));
    info.device = options.device;
    info.weights_digest = DigestWeights(module);
    ASSIGN_OR_RETURN(std::unique_ptr<Tokenizer> tokenizer,
                     LoadModelTokenizer(module, options.path));
    if (tokenizer) info.prompt_length = tokenizer->options().prompt_length;
    backend = std::make_unique<TorchScriptBackend>(
        std::move(module), std::move(info), device, std::move(tokenizer));
  } catch (const std::exception& e) {
    return TorchError(absl::StrCat("cannot load '", options.path, "'"), e);
  }
  RETURN_IF_ERROR(backend->WarmUp());
  return backend;
}

}  // namespace actioncache::engine
