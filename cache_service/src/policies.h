// Constructors behind NewReplacementPolicy (internal to the library).
#ifndef ACTIONCACHE_CACHE_SRC_POLICIES_H_
#define ACTIONCACHE_CACHE_SRC_POLICIES_H_

#include <memory>

#include "actioncache/cache/replacement_policy.h"

namespace actioncache::cache {

// LRU, LFU or FIFO (kind must not be kRandom).
std::unique_ptr<ReplacementPolicy> NewOrderedPolicy(PolicyKind kind);
std::unique_ptr<ReplacementPolicy> NewRandomPolicy(uint64_t seed);

}  // namespace actioncache::cache

#endif  // ACTIONCACHE_CACHE_SRC_POLICIES_H_
