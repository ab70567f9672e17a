#include "sqlite_codec.h"

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include <zlib.h>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "actioncache/cache/store.h"
#include "actioncache/cache/types.h"

namespace actioncache::cache::sqlite {

absl::Status CheckEntryIds(const std::vector<StoredEntry>& entries) {
  for (const StoredEntry& entry : entries) {
    if (entry.id == 0 || entry.id > kMaxEntryId) {
      return absl::InvalidArgumentError(
          absl::StrCat("entry id ", entry.id, " is out of range"));
    }
  }
  return absl::OkStatus();
}

namespace {

uLong Crc(uLong crc, absl::string_view bytes) {
  // zlib takes a uInt length: feed very large BLOBs in pieces.
  constexpr size_t kPiece = 1u << 30;
  for (size_t at = 0; at < bytes.size(); at += kPiece) {
    const size_t n = std::min(kPiece, bytes.size() - at);
    crc = crc32(crc, reinterpret_cast<const Bytef*>(bytes.data() + at),
                static_cast<uInt>(n));
  }
  return crc;
}

template <typename T>
absl::string_view Raw(const T& value) {
  return absl::string_view(reinterpret_cast<const char*>(&value), sizeof(T));
}

}  // namespace

uint32_t EntryChecksum(EntryId id, int64_t step, absl::string_view episode_id,
                       absl::string_view key_bytes,
                       absl::string_view value_bytes) {
  // Lengths go in too, so bytes cannot move between fields unnoticed.
  const uint64_t lengths[3] = {episode_id.size(), key_bytes.size(),
                               value_bytes.size()};
  uLong crc = crc32(0L, Z_NULL, 0);
  crc = Crc(crc, Raw(id));
  crc = Crc(crc, Raw(step));
  crc = Crc(crc, Raw(lengths));
  crc = Crc(crc, episode_id);
  crc = Crc(crc, key_bytes);
  crc = Crc(crc, value_bytes);
  return static_cast<uint32_t>(crc);
}

std::string EncodeShape(const std::vector<int64_t>& shape) {
  return absl::StrJoin(shape, ",");
}

absl::StatusOr<std::vector<int64_t>> DecodeShape(absl::string_view text) {
  std::vector<int64_t> shape;
  if (text.empty()) return shape;
  for (absl::string_view part : absl::StrSplit(text, ',')) {
    int64_t dim = 0;
    if (!absl::SimpleAtoi(part, &dim)) {
      return absl::DataLossError(
          absl::StrCat("stored value_shape '", text, "' is malformed"));
    }
    shape.push_back(dim);
  }
  return shape;
}

int64_t EncodeState(EpisodeState state) {
  switch (state) {
    case EpisodeState::kCommitted:
      return 1;
    case EpisodeState::kAborted:
      return 2;
    case EpisodeState::kExpired:
      return 3;
    case EpisodeState::kPending:
      break;
  }
  return 0;
}

absl::StatusOr<EpisodeState> DecodeState(int64_t code) {
  switch (code) {
    case 1:
      return EpisodeState::kCommitted;
    case 2:
      return EpisodeState::kAborted;
    case 3:
      return EpisodeState::kExpired;
    default:
      break;
  }
  return absl::DataLossError(absl::StrCat("stored episode state ", code));
}

absl::StatusOr<PolicyKind> DecodePolicy(const std::string& name) {
  absl::StatusOr<PolicyKind> policy = ParsePolicyName(name);
  if (!policy.ok()) {
    return absl::DataLossError(absl::StrCat("stored policy '", name,
                                            "': ", policy.status().message()));
  }
  return policy;
}

}  // namespace actioncache::cache::sqlite
