#include "checkpoint_codec.h"

#include <cstring>

#include "put_bytes.h"

namespace actioncache::cache {
namespace {

constexpr char kMagic[4] = {'A', 'C', 'K', '1'};
constexpr uint32_t kVersion = 1;
constexpr size_t kHeader = 4 + 4 + 8 + 8 + 8 + 8;
constexpr size_t kRecord = 4 * 8;


template <typename T>
T Get(const char*& p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  p += sizeof(T);
  return v;
}

}  // namespace

std::string EncodeCheckpoint(const PolicyCheckpoint& c) {
  std::string out;
  out.reserve(kHeader + c.records.size() * kRecord);
  out.append(kMagic, 4);
  Put<uint32_t>(out, kVersion);
  Put<int64_t>(out, c.hits);
  Put<int64_t>(out, c.misses);
  Put<double>(out, c.hit_similarity_sum);
  Put<uint64_t>(out, c.records.size());
  for (const PolicyRecord& r : c.records) {
    Put<uint64_t>(out, r.id);
    Put<uint64_t>(out, r.frequency);
    Put<uint64_t>(out, r.last_access);
    Put<uint64_t>(out, r.insertion);
  }
  return out;
}

absl::StatusOr<PolicyCheckpoint> DecodeCheckpoint(const std::string& blob) {
  if (blob.size() < kHeader || std::memcmp(blob.data(), kMagic, 4) != 0) {
    return absl::DataLossError("policy checkpoint has a bad header");
  }
  const char* p = blob.data() + 4;
  if (Get<uint32_t>(p) != kVersion) {
    return absl::DataLossError("policy checkpoint has an unknown version");
  }
  PolicyCheckpoint c;
  c.hits = Get<int64_t>(p);
  c.misses = Get<int64_t>(p);
  c.hit_similarity_sum = Get<double>(p);
  const uint64_t n = Get<uint64_t>(p);
  if (n > (blob.size() - kHeader) / kRecord ||
      blob.size() != kHeader + n * kRecord) {
    return absl::DataLossError("policy checkpoint is truncated");
  }
  c.records.resize(n);
  for (PolicyRecord& r : c.records) {
    r.id = Get<uint64_t>(p);
    r.frequency = Get<uint64_t>(p);
    r.last_access = Get<uint64_t>(p);
    r.insertion = Get<uint64_t>(p);
  }
  return c;
}

}  // namespace actioncache::cache
