// A plugin (dlopen'ed by sentencepiece_bridge.cc) with a C API over
// Debian's libsentencepiece. That library carries its own copy of
// protobuf's internals and exports them; linked into a process that also
// runs libprotobuf (LibTorch, gRPC), the two interpose and the process
// crashes at start-up. Loaded with RTLD_LOCAL | RTLD_DEEPBIND, the copy
// stays private to this plugin.
#include <sentencepiece_processor.h>

#include <cstring>
#include <string>
#include <vector>

namespace {

void SetError(const std::string& message, char* error, size_t size) {
  if (size == 0) return;
  std::strncpy(error, message.c_str(), size - 1);
  error[size - 1] = '\0';
}

}  // namespace

extern "C" {

void* ac_spm_load(const char* path, char* error, size_t error_size) {
  auto* p = new sentencepiece::SentencePieceProcessor();
  const sentencepiece::util::Status s = p->Load(path);
  if (s.ok()) return p;
  SetError(s.ToString(), error, error_size);
  delete p;
  return nullptr;
}

void ac_spm_free(void* model) {
  delete static_cast<sentencepiece::SentencePieceProcessor*>(model);
}

// Writes up to `capacity` ids and sets *count to how many there are; 0 on
// success, -1 with `error` set on failure.
int ac_spm_encode(const void* model, const char* text, size_t length, int* ids,
                  size_t capacity, size_t* count, char* error,
                  size_t error_size) {
  std::vector<int> out;
  const sentencepiece::util::Status s =
      static_cast<const sentencepiece::SentencePieceProcessor*>(model)->Encode(
          std::string(text, length), &out);
  if (!s.ok()) {
    SetError(s.ToString(), error, error_size);
    return -1;
  }
  *count = out.size();
  for (size_t i = 0; i < out.size() && i < capacity; ++i) ids[i] = out[i];
  return 0;
}

int ac_spm_bos_id(const void* model) {
  return static_cast<const sentencepiece::SentencePieceProcessor*>(model)->bos_id();
}

}  // extern "C"
