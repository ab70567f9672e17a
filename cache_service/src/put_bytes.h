// Appending fixed-size values to a byte string as the host lays them out,
// for the little-endian binary files of the cache library (checkpoints,
// traces). Internal.
#ifndef ACTIONCACHE_CACHE_SRC_PUT_BYTES_H_
#define ACTIONCACHE_CACHE_SRC_PUT_BYTES_H_

#include <cstring>
#include <string>

namespace actioncache::cache {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the cache's binary files are written by copying host values");

template <typename T>
void Put(std::string& out, T v) {
  char buf[sizeof(T)];
  std::memcpy(buf, &v, sizeof(T));
  out.append(buf, sizeof(T));
}

}  // namespace actioncache::cache

#endif  // ACTIONCACHE_CACHE_SRC_PUT_BYTES_H_
