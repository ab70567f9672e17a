// The TorchScript backend. Every entry point catches c10::Error (and
// std::exception) and returns a Status.
#include "actioncache/engine/torchscript_backend.h"

#include <ATen/Parallel.h>
#include <torch/csrc/jit/runtime/graph_executor.h>
#include <torch/script.h>

#include <atomic>
#include <map>

#include "absl/strings/str_cat.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/engine/tokenizer.h"
#include "torch_support.h"
#include "torchscript_metadata.h"

namespace actioncache::engine {
namespace {

// Thread-safety: the module is only read after loading; TorchScript
// methods are reentrant for inference, so calls may run concurrently.
class TorchScriptBackend final : public TorchBackend {
 public:
  TorchScriptBackend(torch::jit::Module module, ModelInfo info,
                     torch::Device device, std::unique_ptr<Tokenizer> tokenizer,
                     PromptTemplate prompt)
      : TorchBackend(std::move(info), device, std::move(tokenizer),
                     std::move(prompt)),
        module_(std::move(module)) {
    for (const at::Tensor& p : module_.parameters()) {
      if (!p.is_cpu() || !p.is_contiguous()) continue;
      weights_.emplace_back(static_cast<const unsigned char*>(p.data_ptr()),
                            p.nbytes());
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

 protected:
  absl::StatusOr<std::unique_ptr<EncodedBatch>> EncodeTensors(
      absl::Span<const Observation* const> batch) override;
  at::Tensor RunVelocity(const at::Tensor& x, const at::Tensor& tau,
                         const TensorDict& cond) override {
    return module_.get_method("velocity")({x, tau, cond}).toTensor();
  }

 private:
  absl::StatusOr<TensorDict> EncodeGroup(
      absl::Span<const Observation* const> batch, const std::vector<int>& rows);

  torch::jit::Module module_;
  // The parameters' memory where it is on the CPU, for PrefetchHead.
  std::vector<std::pair<const unsigned char*, size_t>> weights_;
  std::atomic<unsigned char> prefetched_{0};
};

// One encode() call for rows sharing an instruction (all rows, for a
// token model).
absl::StatusOr<TensorDict> TorchScriptBackend::EncodeGroup(
    absl::Span<const Observation* const> batch, const std::vector<int>& rows) {
  TensorDict obs;
  for (const TensorSpec& spec : info_.observation_spec) {
    obs.insert(spec.name, StackRows(batch, rows, spec, device_));
  }
  if (tokenizer_) {
    RETURN_IF_ERROR(AddTokens(*tokenizer_, prompt_, batch, rows, device_, obs));
  }
  // A token model reads the ids; its rows may have different instructions.
  c10::IValue out = module_.get_method("encode")(
      {obs, tokenizer_ ? std::string() : batch[rows[0]]->instruction});
  TensorDict dict = c10::impl::toTypedDict<std::string, at::Tensor>(
      out.toGenericDict());
  RETURN_IF_ERROR(CheckEncoded(dict, static_cast<int64_t>(rows.size())));
  return dict;
}

absl::StatusOr<std::unique_ptr<EncodedBatch>> TorchScriptBackend::EncodeTensors(
    absl::Span<const Observation* const> batch) {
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

}  // namespace

absl::StatusOr<std::unique_ptr<ModelBackend>> LoadTorchScriptModel(
    const ModelFileOptions& options) {
  std::unique_ptr<TorchScriptBackend> backend;
  try {
    if (options.threads > 0) at::set_num_threads(options.threads);
    if (options.blas_threads > 0) SetBlasThreads(options.blas_threads);
    torch::jit::getProfilingMode() = options.jit_profiling;
    torch::jit::getExecutorMode() = options.jit_profiling;
    const torch::Device device(options.device);
    torch::jit::Module module = torch::jit::load(options.path, device);
    module.eval();
    ASSIGN_OR_RETURN(ModelInfo info, ReadInfo(module));
    info.device = options.device;
    info.weights_digest = DigestWeights(module);
    ASSIGN_OR_RETURN(std::unique_ptr<Tokenizer> tokenizer,
                     LoadModelTokenizer(module, options.path));
    if (tokenizer) info.prompt_length = tokenizer->options().prompt_length;
    ASSIGN_OR_RETURN(PromptTemplate prompt, ReadPromptTemplate(module, info));
    backend = std::make_unique<TorchScriptBackend>(
        std::move(module), std::move(info), device, std::move(tokenizer),
        std::move(prompt));
  } catch (const std::exception& e) {
    return TorchError(absl::StrCat("cannot load '", options.path, "'"), e);
  }
  RETURN_IF_ERROR(backend->WarmUp());
  return backend;
}

}  // namespace actioncache::engine
