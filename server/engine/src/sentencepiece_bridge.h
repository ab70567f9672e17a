// A narrow bridge to Debian's libsentencepiece (internal), through a
// plugin (sentencepiece_shim.cc) loaded with private symbols: the library
// exports its own copy of protobuf's internals, and its header declares
// `namespace absl { using std::string_view; }`, which clashes with
// Abseil's own absl::string_view. Only the plugin includes that header;
// this one uses the standard library alone.
//
// Thread-safety: a loaded Model is immutable; Encode may run concurrently.
#ifndef ACTIONCACHE_ENGINE_SRC_SENTENCEPIECE_BRIDGE_H_
#define ACTIONCACHE_ENGINE_SRC_SENTENCEPIECE_BRIDGE_H_

#include <memory>
#include <string>
#include <vector>

namespace actioncache::engine::spm {

class Model;

// The SentencePiece model in file `path`; null with *error on failure.
std::shared_ptr<const Model> LoadModel(const std::string& path,
                                       std::string* error);
// The ids of `text`; false with *error on failure.
bool Encode(const Model& model, const std::string& text, std::vector<int>* ids,
            std::string* error);
// The model's BOS id, or -1 if it has none.
int BosId(const Model& model);

}  // namespace actioncache::engine::spm

#endif  // ACTIONCACHE_ENGINE_SRC_SENTENCEPIECE_BRIDGE_H_
