// LoadSentencePieceTokenizer in a build without libsentencepiece.
#include "actioncache/engine/tokenizer.h"

namespace actioncache::engine {

absl::StatusOr<std::unique_ptr<Tokenizer>> LoadSentencePieceTokenizer(
    const std::string& path, const TokenizerOptions&) {
  return absl::UnimplementedError(
      "this build has no SentencePiece (libsentencepiece-dev): cannot load the "
      "tokenizer '" + path + "'");
}

}  // namespace actioncache::engine
