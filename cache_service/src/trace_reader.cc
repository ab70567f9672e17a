// ReadTrace: decodes the format documented in trace.h. Every read is
// bounds-checked against its record, so a torn or corrupt file yields an
// error or a shorter trace, never a read past the data.
#include <cstring>
#include <fstream>

#include "absl/strings/str_cat.h"
#include "actioncache/cache/trace.h"

namespace actioncache::cache {
namespace {

constexpr char kMagic[4] = {'A', 'C', 'T', 'R'};
constexpr uint32_t kVersion = 1;
constexpr size_t kHeader = 8;
constexpr uint8_t kReadOnly = 1, kPrefill = 2, kHit = 4;

// A cursor over one record's body; any read past the end clears ok.
struct Cursor {
  const char* p;
  const char* end;
  bool ok = true;

  template <typename T>
  T Get() {
    T v{};
    if (!Take(sizeof(T))) return v;
    std::memcpy(&v, p - sizeof(T), sizeof(T));
    return v;
  }
  bool Take(size_t n) {
    if (!ok || static_cast<size_t>(end - p) < n) return ok = false;
    p += n;
    return true;
  }
  std::string String() {
    const uint32_t n = Get<uint32_t>();
    return Take(n) ? std::string(p - n, n) : std::string();
  }
  std::vector<float> Key() {
    const uint32_t n = Get<uint32_t>();
    if (n > static_cast<size_t>(end - p) / sizeof(float)) ok = false;
    std::vector<float> key(ok ? n : 0);
    if (Take(key.size() * sizeof(float)) && !key.empty()) {
      std::memcpy(key.data(), p - key.size() * sizeof(float),
                  key.size() * sizeof(float));
    }
    return key;
  }
};

void DecodeLookup(Cursor& c, TraceRecord& r) {
  const uint8_t flags = c.Get<uint8_t>();
  r.read_only = flags & kReadOnly;
  r.prefill = flags & kPrefill;
  r.hit = flags & kHit;
  r.similarity = c.Get<float>();
  r.t_hit = c.Get<float>();
  r.entry_id = c.Get<uint64_t>();
  r.key = c.Key();
}

void DecodeCommit(Cursor& c, TraceRecord& r) {
  r.episode_id = c.String();
  const uint32_t n = c.Get<uint32_t>();
  // Each key takes at least its 4-byte count, which bounds n.
  if (n > static_cast<size_t>(c.end - c.p) / 4) c.ok = false;
  for (uint32_t i = 0; c.ok && i < n; ++i) r.keys.push_back(c.Key());
}

absl::StatusOr<TraceRecord> DecodeBody(const char* body, size_t size) {
  Cursor c{body, body + size};
  TraceRecord r;
  const uint8_t kind = c.Get<uint8_t>();
  r.kind = static_cast<TraceRecordKind>(kind);
  r.sequence = c.Get<uint64_t>();
  r.time_unix_micros = c.Get<int64_t>();
  r.ns = c.String();
  switch (r.kind) {
    case TraceRecordKind::kLookup: DecodeLookup(c, r); break;
    case TraceRecordKind::kCommit: DecodeCommit(c, r); break;
    case TraceRecordKind::kAbort: r.episode_id = c.String(); break;
    default:
      return absl::DataLossError(absl::StrCat("unknown record kind ", kind));
  }
  if (!c.ok || c.p != c.end) {
    return absl::DataLossError("record body does not match its length");
  }
  return r;
}

absl::Status CheckHeader(const std::string& data, const std::string& path) {
  if (data.size() < kHeader || std::memcmp(data.data(), kMagic, 4) != 0) {
    return absl::DataLossError(absl::StrCat(path, " is not a trace file"));
  }
  uint32_t version;
  std::memcpy(&version, data.data() + 4, sizeof(version));
  if (version != kVersion) {
    return absl::UnimplementedError(absl::StrCat(
        path, " has trace version ", version, "; this reader knows ",
        kVersion));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<std::vector<TraceRecord>> ReadTrace(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open ", path));
  std::string data(static_cast<size_t>(in.tellg()), '\0');
  in.seekg(0);
  if (!in.read(data.data(), data.size())) {
    return absl::DataLossError(absl::StrCat("cannot read ", path));
  }
  if (absl::Status s = CheckHeader(data, path); !s.ok()) return s;
  std::vector<TraceRecord> records;
  size_t at = kHeader;
  while (data.size() - at >= 4) {
    uint32_t length;
    std::memcpy(&length, data.data() + at, sizeof(length));
    if (data.size() - at - 4 < length) break;  // truncated last record
    absl::StatusOr<TraceRecord> r = DecodeBody(data.data() + at + 4, length);
    if (!r.ok()) {
      return absl::DataLossError(absl::StrCat(path, " at byte ", at, ": ",
                                              r.status().message()));
    }
    records.push_back(*std::move(r));
    at += 4 + length;
  }
  return records;
}

}  // namespace actioncache::cache
