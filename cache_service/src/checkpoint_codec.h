// Binary layout of a namespace's policy checkpoint (internal).
//
//   "ACK1" | u32 version=1 | i64 hits | i64 misses | f64 hit_similarity_sum
//   | u64 n | n x (u64 id, u64 frequency, u64 last_access, u64 insertion)
//
// All little-endian. The checkpoint is advisory: entries are always
// recovered from their own table, and a checkpoint that fails to decode
// only loses eviction order and lookup counters.
#ifndef ACTIONCACHE_CACHE_SRC_CHECKPOINT_CODEC_H_
#define ACTIONCACHE_CACHE_SRC_CHECKPOINT_CODEC_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "actioncache/cache/replacement_policy.h"

namespace actioncache::cache {

struct PolicyCheckpoint {
  int64_t hits = 0;
  int64_t misses = 0;
  double hit_similarity_sum = 0;
  std::vector<PolicyRecord> records;
};

std::string EncodeCheckpoint(const PolicyCheckpoint& checkpoint);
absl::StatusOr<PolicyCheckpoint> DecodeCheckpoint(const std::string& blob);

}  // namespace actioncache::cache

#endif  // ACTIONCACHE_CACHE_SRC_CHECKPOINT_CODEC_H_
