#include "actioncache/engine/tokenizer.h"

#include "absl/strings/str_cat.h"
#include "sentencepiece_bridge.h"

namespace actioncache::engine {
namespace {

class SentencePieceTokenizer final : public Tokenizer {
 public:
  SentencePieceTokenizer(std::shared_ptr<const spm::Model> model,
                         const TokenizerOptions& options)
      : model_(std::move(model)), options_(options) {}

  absl::StatusOr<Prompt> Tokenize(absl::string_view instruction) const override {
    std::vector<int> pieces;
    std::string error;
    if (!spm::Encode(*model_, std::string(instruction), &pieces, &error)) {
      return absl::InvalidArgumentError(
          absl::StrCat("cannot tokenize the instruction: ", error));
    }
    const size_t length = options_.prompt_length;
    Prompt p{std::vector<int64_t>(length, options_.pad_id),
             std::vector<uint8_t>(length, 0)};
    size_t at = 0;
    const int bos = spm::BosId(*model_);
    if (options_.add_bos && bos >= 0 && at < length) {
      p.ids[at] = bos;
      p.mask[at++] = 1;
    }
    for (size_t i = 0; i < pieces.size() && at < length; ++i) {
      p.ids[at] = pieces[i];
      p.mask[at++] = 1;
    }
    return p;
  }

  const TokenizerOptions& options() const override { return options_; }

 private:
  const std::shared_ptr<const spm::Model> model_;
  const TokenizerOptions options_;
};

}  // namespace

absl::StatusOr<std::unique_ptr<Tokenizer>> LoadSentencePieceTokenizer(
    const std::string& path, const TokenizerOptions& options) {
  if (options.prompt_length < 1 || options.prompt_length > 65536) {
    return absl::InvalidArgumentError("prompt_length must be in 1..65536");
  }
  std::string error;
  std::shared_ptr<const spm::Model> model = spm::LoadModel(path, &error);
  if (!model) {
    return absl::InvalidArgumentError(
        absl::StrCat("cannot load the tokenizer '", path, "': ", error));
  }
  return std::make_unique<SentencePieceTokenizer>(std::move(model), options);
}

}  // namespace actioncache::engine
