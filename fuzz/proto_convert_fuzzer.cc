// The cache service's proto-to-cache conversions on arbitrary bytes: the
// first byte picks the message, the rest is parsed as it. What converts
// must then pass (or be refused by) the cache's own validation, never
// crash it.
#include <cstddef>
#include <cstdint>

#include "actioncache/cache/types.h"
#include "actioncache/cache_proto/proto_convert.h"

namespace {

template <typename Proto>
bool Parse(const uint8_t* data, size_t size, Proto* out) {
  return out->ParseFromArray(data, static_cast<int>(size));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace v1 = actioncache::v1;
  namespace cg = actioncache::cache_proto;
  if (size == 0) return 0;
  const uint8_t kind = data[0] % 6;
  ++data;
  --size;
  switch (kind) {
    case 0: {
      v1::NamespaceConfig p;
      if (!Parse(data, size, &p)) return 0;
      auto c = cg::FromProto(p);
      if (c.ok()) (void)actioncache::cache::ValidateNamespaceConfig(*c);
      break;
    }
    case 1: {
      v1::Namespace p;
      if (Parse(data, size, &p)) (void)cg::FromProto(p);
      break;
    }
    case 2: {
      v1::LookupResponse p;
      if (Parse(data, size, &p)) (void)cg::FromProto(p);
      break;
    }
    case 3: {
      v1::LookupBatchRequest p;
      if (!Parse(data, size, &p)) return 0;
      (void)cg::FromProto(p.options());
      (void)cg::FromProto(p.steps());
      break;
    }
    case 4: {
      v1::CommitRequest p;
      if (Parse(data, size, &p)) (void)cg::FromProto(p);
      break;
    }
    default: {
      v1::PurgeRequest p;
      if (Parse(data, size, &p)) (void)cg::FromProto(p);
      break;
    }
  }
  return 0;
}
