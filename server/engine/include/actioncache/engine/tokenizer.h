// Instruction tokens for models that read token ids instead of a string
// (DESIGN section 3). Real VLAs tokenize outside the network (PaliGemma's
// SentencePiece model for pi0 and pi0.5), and TorchScript cannot run a
// SentencePiece tokenizer, so the server does it and pads:
//
//   ids  = [BOS] + SentencePiece(instruction), cut to L, then pad_id up to L
//   mask = 1 for the real ids, 0 for the padding
//
// A model asks for this with three metadata attributes (the TorchScript
// backend reads them): `tokenizer` (the SentencePiece model's file name,
// beside the model file), `prompt_length` (L) and optionally
// `pad_token_id` (0 by default) and `add_bos` (true by default). Its
// encode() then finds "instruction_tokens" (int64 [B, L]) and
// "instruction_mask" (bool [B, L]) in the observation dict, and rows with
// different instructions share one call.
//
// Thread-safety: Tokenize may be called concurrently.
#ifndef ACTIONCACHE_ENGINE_TOKENIZER_H_
#define ACTIONCACHE_ENGINE_TOKENIZER_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace actioncache::engine {

struct TokenizerOptions {
  int prompt_length = 0;  // L, >= 1
  int pad_id = 0;         // fills the positions after the instruction
  bool add_bos = true;    // start with the model's BOS id, if it has one
};

// One instruction, padded or cut to L.
struct Prompt {
  std::vector<int64_t> ids;   // L
  std::vector<uint8_t> mask;  // L: 1 for real ids, 0 for padding
};

class Tokenizer {
 public:
  virtual ~Tokenizer() = default;
  virtual absl::StatusOr<Prompt> Tokenize(absl::string_view instruction) const = 0;
  virtual const TokenizerOptions& options() const = 0;
};

// A SentencePiece model file (spm_train's NAME.model). INVALID_ARGUMENT
// if it cannot be loaded or the options are out of range.
absl::StatusOr<std::unique_ptr<Tokenizer>> LoadSentencePieceTokenizer(
    const std::string& path, const TokenizerOptions& options);

}  // namespace actioncache::engine

#endif  // ACTIONCACHE_ENGINE_TOKENIZER_H_
