#include "sentencepiece_bridge.h"

#include <dlfcn.h>

namespace actioncache::engine::spm {
namespace {

// The plugin's C API (sentencepiece_shim.cc).
struct Api {
  void* (*load)(const char*, char*, size_t);
  void (*free)(void*);
  int (*encode)(const void*, const char*, size_t, int*, size_t, size_t*, char*,
                size_t);
  int (*bos_id)(const void*);
};

// AC_SPM_SHIM is the plugin's path in the build tree; an installed plugin
// is found by the dynamic loader's search path.
void* OpenShim(std::string* error) {
  const int flags = RTLD_NOW | RTLD_LOCAL | RTLD_DEEPBIND;
  void* handle = dlopen(AC_SPM_SHIM, flags);
  if (!handle) handle = dlopen("libac_spm_shim.so", flags);
  if (!handle) *error = dlerror();
  return handle;
}

template <typename Fn>
bool Bind(void* handle, const char* name, Fn* fn, std::string* error) {
  *fn = reinterpret_cast<Fn>(dlsym(handle, name));
  if (!*fn) *error = std::string("tokenizer plugin lacks ") + name;
  return *fn != nullptr;
}

}  // namespace

class Model {
 public:
  ~Model() {
    if (processor) api.free(processor);
    if (handle) dlclose(handle);
  }
  void* handle = nullptr;
  Api api{};
  void* processor = nullptr;
};

std::shared_ptr<const Model> LoadModel(const std::string& path,
                                       std::string* error) {
  auto m = std::make_shared<Model>();
  m->handle = OpenShim(error);
  if (!m->handle || !Bind(m->handle, "ac_spm_load", &m->api.load, error) ||
      !Bind(m->handle, "ac_spm_free", &m->api.free, error) ||
      !Bind(m->handle, "ac_spm_encode", &m->api.encode, error) ||
      !Bind(m->handle, "ac_spm_bos_id", &m->api.bos_id, error)) {
    return nullptr;
  }
  char message[512] = "";
  m->processor = m->api.load(path.c_str(), message, sizeof message);
  if (!m->processor) {
    *error = message;
    return nullptr;
  }
  return m;
}

bool Encode(const Model& model, const std::string& text, std::vector<int>* ids,
            std::string* error) {
  char message[512] = "";
  ids->resize(text.size() + 16);  // a piece covers at least one byte
  size_t count = 0;
  if (model.api.encode(model.processor, text.data(), text.size(), ids->data(),
                       ids->size(), &count, message, sizeof message) != 0) {
    *error = message;
    return false;
  }
  ids->resize(count);
  return true;
}

int BosId(const Model& model) { return model.api.bos_id(model.processor); }

}  // namespace actioncache::engine::spm
