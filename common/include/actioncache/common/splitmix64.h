// SplitMix64 (Steele, Lea, Flood 2014): the project's one specified PRNG.
//
// Everything that must be bit-identical across machines, builds and
// replicas (the Random replacement policy, the key projection R) draws from
// this generator, never from <random> distributions, whose output is
// implementation-defined.
//
// Thread-safety: a SplitMix64 object is a value; use one per thread.
#ifndef ACTIONCACHE_COMMON_SPLITMIX64_H_
#define ACTIONCACHE_COMMON_SPLITMIX64_H_

#include <cstdint>

namespace actioncache {

class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}

  // SplitMix64's output function: a bijective 64-bit mixer, also used to
  // derive independent seeds (e.g. one per projection row).
  static uint64_t Mix(uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }

  uint64_t Next() { return Mix(state_ += 0x9E3779B97F4A7C15ULL); }

  // Uniform integer in [0, bound), bound >= 1, by Lemire's multiply-shift
  // with rejection (exactly uniform, specified to the bit).
  uint64_t Uniform(uint64_t bound) {
    const uint64_t threshold = (0 - bound) % bound;
    for (;;) {
      const unsigned __int128 m =
          static_cast<unsigned __int128>(Next()) * bound;
      if (static_cast<uint64_t>(m) >= threshold) {
        return static_cast<uint64_t>(m >> 64);
      }
    }
  }

  uint64_t state() const { return state_; }

 private:
  uint64_t state_;
};

}  // namespace actioncache

#endif  // ACTIONCACHE_COMMON_SPLITMIX64_H_
