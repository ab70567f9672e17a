// The AOTInductor backend (LibTorch >= 2.6 only; aoti_unavailable.cc
// stands in elsewhere). Every entry point catches std::exception and
// returns a Status.
#include "actioncache/engine/aoti_backend.h"

#include <ATen/Parallel.h>
#include <torch/csrc/inductor/aoti_package/model_package_loader.h>

#include "absl/strings/str_cat.h"
#include "absl/synchronization/mutex.h"
#include "actioncache/common/read_file.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/engine/weights_digest.h"
#include "torch_support.h"

namespace actioncache::engine {
namespace {

using Loader = torch::inductor::AOTIModelPackageLoader;

// Thread-safety: calls into the package are serialised by run_mu_ (one
// runner per model).
class AotiBackend final : public TorchBackend {
 public:
  AotiBackend(std::unique_ptr<Loader> encode, std::unique_ptr<Loader> velocity,
              PackageContract contract, torch::Device device,
              std::unique_ptr<Tokenizer> tokenizer)
      : TorchBackend(contract.info, device, std::move(tokenizer),
                     contract.prompt),
        encode_(std::move(encode)),
        velocity_(std::move(velocity)),
        contract_(std::move(contract)) {}

 protected:
  absl::StatusOr<std::unique_ptr<EncodedBatch>> EncodeTensors(
      absl::Span<const Observation* const> batch) override;

  at::Tensor RunVelocity(const at::Tensor& x, const at::Tensor& tau,
                         const TensorDict& cond) override {
    std::vector<at::Tensor> inputs = {x, tau};
    for (const std::string& name : contract_.encode_outputs) {
      inputs.push_back(cond.at(name));
    }
    std::vector<at::Tensor> out = Run(*velocity_, inputs);
    TORCH_CHECK(out.size() == 1, "velocity must return one tensor");
    return out[0];
  }

 private:
  std::vector<at::Tensor> Run(Loader& loader, std::vector<at::Tensor>& inputs) {
    absl::MutexLock lock(&run_mu_);
    return loader.run(inputs);
  }

  std::unique_ptr<Loader> encode_, velocity_;
  const PackageContract contract_;
  absl::Mutex run_mu_;
};

absl::StatusOr<std::unique_ptr<EncodedBatch>> AotiBackend::EncodeTensors(
    absl::Span<const Observation* const> batch) {
  std::vector<int> rows(batch.size());
  for (size_t i = 0; i < rows.size(); ++i) rows[i] = static_cast<int>(i);
  TensorDict named;
  for (const TensorSpec& spec : info_.observation_spec) {
    named.insert(spec.name, StackRows(batch, rows, spec, device_));
  }
  if (tokenizer_) {
    RETURN_IF_ERROR(AddTokens(*tokenizer_, prompt_, batch, rows, device_, named));
  }
  std::vector<at::Tensor> inputs;
  for (const std::string& name : contract_.encode_inputs) {
    inputs.push_back(named.at(name));
  }
  std::vector<at::Tensor> out = Run(*encode_, inputs);
  if (out.size() != contract_.encode_outputs.size()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "encode returned ", out.size(), " tensors, the metadata names ",
        contract_.encode_outputs.size()));
  }
  TensorDict outputs;
  for (size_t i = 0; i < out.size(); ++i) {
    outputs.insert(contract_.encode_outputs[i], out[i]);
  }
  RETURN_IF_ERROR(CheckEncoded(outputs, static_cast<int64_t>(rows.size())));
  return std::make_unique<TorchEncoded>(std::move(outputs),
                                        static_cast<int>(rows.size()));
}

// SHA-256 of the package file: its weights and its compiled code.
absl::StatusOr<std::string> DigestPackage(const std::string& path) {
  ASSIGN_OR_RETURN(std::string bytes, ReadFileToString(path));
  WeightsDigest d;
  d.Add("package", "bytes", {static_cast<int64_t>(bytes.size())}, bytes);
  return d.Finish();
}

absl::StatusOr<std::unique_ptr<Tokenizer>> PackageTokenizer(
    const PackageContract& c, const std::string& path) {
  if (c.tokenizer.empty()) return std::unique_ptr<Tokenizer>();
  const size_t slash = path.rfind('/');
  const std::string dir = slash == std::string::npos ? "." : path.substr(0, slash);
  return LoadSentencePieceTokenizer(
      c.tokenizer[0] == '/' ? c.tokenizer : dir + "/" + c.tokenizer,
      c.tokenizer_options);
}

}  // namespace

absl::StatusOr<std::unique_ptr<ModelBackend>> LoadAotiModel(
    const ModelFileOptions& options) {
  std::unique_ptr<AotiBackend> backend;
  try {
    if (options.threads > 0) at::set_num_threads(options.threads);
    if (options.blas_threads > 0) SetBlasThreads(options.blas_threads);
    auto encode = std::make_unique<Loader>(options.path, "encode");
    auto velocity = std::make_unique<Loader>(options.path, "velocity");
    const auto raw = encode->get_metadata();
    ASSIGN_OR_RETURN(PackageContract contract,
                     ParsePackageContract({raw.begin(), raw.end()}));
    contract.info.device = options.device;
    ASSIGN_OR_RETURN(contract.info.weights_digest, DigestPackage(options.path));
    ASSIGN_OR_RETURN(std::unique_ptr<Tokenizer> tokenizer,
                     PackageTokenizer(contract, options.path));
    backend = std::make_unique<AotiBackend>(
        std::move(encode), std::move(velocity), std::move(contract),
        torch::Device(options.device), std::move(tokenizer));
  } catch (const std::exception& e) {
    return TorchError(absl::StrCat("cannot load '", options.path, "'"), e);
  }
  RETURN_IF_ERROR(backend->WarmUp());
  return backend;
}

}  // namespace actioncache::engine
