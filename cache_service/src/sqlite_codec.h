// How the SQLite store encodes values that have no direct SQL type
// (internal): float and id arrays as BLOBs, value shapes as text, episode
// states as fixed integers, entry ids as INTEGER.
//
// BLOBs hold little-endian values (the only hosts this builds for), so a
// float read back is bit-identical to the one written.
#ifndef ACTIONCACHE_CACHE_SRC_SQLITE_CODEC_H_
#define ACTIONCACHE_CACHE_SRC_SQLITE_CODEC_H_

#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "absl/base/config.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "actioncache/cache/store.h"
#include "actioncache/cache/types.h"

// BLOB columns are written with memcpy of host values; on a big-endian host
// the files would not match the documented little-endian format.
#if !defined(ABSL_IS_LITTLE_ENDIAN)
#error "sqlite_codec.h assumes a little-endian host"
#endif

namespace actioncache::cache::sqlite {

// Ids are stored as SQLite INTEGER (int64). Keeping them below INT64_MAX
// keeps ORDER BY id equal to unsigned order and lets "max id + 1" fit.
inline constexpr EntryId kMaxEntryId =
    static_cast<EntryId>(std::numeric_limits<int64_t>::max()) - 1;

inline int64_t ToSqlId(EntryId id) { return static_cast<int64_t>(id); }

// INVALID_ARGUMENT unless every id is in [1, kMaxEntryId].
absl::Status CheckEntryIds(const std::vector<StoredEntry>& entries);

// The raw bytes of `values`, to bind as a BLOB; valid while `values` is.
template <typename T>
absl::string_view EncodeArray(const std::vector<T>& values) {
  static_assert(std::is_trivially_copyable_v<T>);
  return absl::string_view(reinterpret_cast<const char*>(values.data()),
                           values.size() * sizeof(T));
}

// The inverse of EncodeArray; DATA_LOSS (naming `field`) if `blob` is not
// a whole number of values.
template <typename T>
absl::StatusOr<std::vector<T>> DecodeArray(absl::string_view blob,
                                           absl::string_view field) {
  static_assert(std::is_trivially_copyable_v<T>);
  if (blob.size() % sizeof(T) != 0) {
    return absl::DataLossError(
        absl::StrCat("stored ", field, " has ", blob.size(),
                     " bytes, not a multiple of ", sizeof(T)));
  }
  std::vector<T> out(blob.size() / sizeof(T));
  if (!out.empty()) std::memcpy(out.data(), blob.data(), blob.size());
  return out;
}

// A value shape as comma-separated dimensions ("" when it has none).
std::string EncodeShape(const std::vector<int64_t>& shape);
absl::StatusOr<std::vector<int64_t>> DecodeShape(absl::string_view text);

// Fixed numbers, not the enum's order, so reordering EpisodeState cannot
// change the meaning of stored rows. kPending (never stored) encodes as 0,
// which DecodeState rejects.
int64_t EncodeState(EpisodeState state);
absl::StatusOr<EpisodeState> DecodeState(int64_t code);

// The CRC-32 (zlib's) of what a lookup serves from an entry: its id, step,
// episode id, key and value bytes. Stored beside the row, so that flipped
// bytes, which SQLite's own checks do not see inside a BLOB, are caught
// when the entry is read back.
uint32_t EntryChecksum(EntryId id, int64_t step, absl::string_view episode_id,
                       absl::string_view key_bytes,
                       absl::string_view value_bytes);
inline uint32_t EntryChecksum(const StoredEntry& entry) {
  return EntryChecksum(entry.id, entry.step, entry.episode_id,
                       EncodeArray(entry.key), EncodeArray(entry.value));
}

// PolicyName's inverse, with an unknown name as DATA_LOSS.
absl::StatusOr<PolicyKind> DecodePolicy(const std::string& name);

}  // namespace actioncache::cache::sqlite

#endif  // ACTIONCACHE_CACHE_SRC_SQLITE_CODEC_H_
