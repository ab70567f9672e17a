// Query traces: a file of the traffic a cache saw (lookups with their
// answers, the keys each commit made visible, aborts), so replacement
// policies and T_hit can be compared offline on real traffic
// (actioncache/eval/trace_file.h turns a trace into replay events).
//
//   TraceWriterOptions options;
//   options.path = "/var/tmp/cache.trace";
//   ASSIGN_OR_RETURN(std::unique_ptr<TraceWriter> w, TraceWriter::Open(options));
//   std::unique_ptr<LocalCache> cache =
//       NewTracingCache(std::move(inner), std::move(w));
//   ...
//   ASSIGN_OR_RETURN(std::vector<TraceRecord> records, ReadTrace(path));
//
// File format, version 1. Little-endian throughout; a string is a u32 byte
// length then the bytes; a key is a u32 float count then that many f32.
//
//   header:  "ACTR" (4 bytes)  u32 version (= 1)
//   record:  u32 body_length   body (body_length bytes):
//              u8  kind        1 lookup, 2 commit, 3 abort
//              u64 sequence    1, 2, 3, ... in file order
//              i64 time        microseconds since the Unix epoch
//              string namespace
//              then, by kind:
//     lookup:  u8 flags (bit 0 read_only, bit 1 prefill, bit 2 hit)
//              f32 similarity  f32 t_hit  u64 entry_id
//              key             the query key as the caller gave it
//     commit:  string episode_id  u32 n  then n keys, in step order
//     abort:   string episode_id
//
// Records are appended in the order the calls returned. Only successful
// calls are recorded; a repeated (replayed) Commit or Abort is not. A
// process killed mid-write leaves a truncated last record, which readers
// drop. An expired episode leaves no record.
#ifndef ACTIONCACHE_CACHE_TRACE_H_
#define ACTIONCACHE_CACHE_TRACE_H_

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/synchronization/mutex.h"
#include "absl/types/span.h"
#include "actioncache/cache/local_cache.h"
#include "actioncache/cache/types.h"
#include "actioncache/common/clock.h"

namespace actioncache::cache {

enum class TraceRecordKind : uint8_t { kLookup = 1, kCommit = 2, kAbort = 3 };

// One decoded record. Fields not used by `kind` keep their defaults.
struct TraceRecord {
  TraceRecordKind kind = TraceRecordKind::kLookup;
  uint64_t sequence = 0;
  int64_t time_unix_micros = 0;
  std::string ns;

  // kLookup
  bool read_only = false;
  bool prefill = false;
  bool hit = false;
  float similarity = -1.0f;  // to the nearest entry (-1: namespace empty)
  float t_hit = 0.0f;        // threshold the decision used
  EntryId entry_id = 0;
  std::vector<float> key;

  // kCommit, kAbort
  std::string episode_id;
  std::vector<std::vector<float>> keys;  // kCommit: in step order
};

struct TraceWriterOptions {
  // Created, or replaced if it exists.
  std::string path;
  // Record timestamps. nullptr: the system clock. Not owned; must outlive
  // the writer.
  const Clock* clock = nullptr;
  // stdio buffer. Larger means fewer write calls, but more lookups lost
  // if the process is killed between flushes.
  size_t buffer_bytes = 1 << 20;
};

// Appends records to a trace file. Flushes (to the OS, no fsync: a trace
// survives a process kill, not a power loss) after each commit record, on
// Flush() and at destruction.
//
// Thread-safety: every method may be called concurrently; records are
// serialised by an internal mutex, so sequence numbers follow file order.
class TraceWriter {
 public:
  static absl::StatusOr<std::unique_ptr<TraceWriter>> Open(
      const TraceWriterOptions& options);
  ~TraceWriter();
  TraceWriter(const TraceWriter&) = delete;
  TraceWriter& operator=(const TraceWriter&) = delete;

  absl::Status AppendLookup(absl::string_view ns, const LookupOptions& options,
                            absl::Span<const float> key,
                            const LookupResult& result);
  absl::Status AppendCommit(absl::string_view ns, absl::string_view episode_id,
                            const std::vector<std::vector<float>>& keys);
  absl::Status AppendAbort(absl::string_view ns, absl::string_view episode_id);
  absl::Status Flush();

  uint64_t records_written() const;

 private:
  TraceWriter(std::FILE* file, std::string path, const Clock* clock);
  // `kind_body` is the part of the body after the namespace.
  absl::Status Append(TraceRecordKind kind, absl::string_view ns,
                      const std::string& kind_body, bool flush);
  absl::Status FlushLocked() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  const std::string path_;
  const Clock* const clock_;
  RealClock real_clock_;

  mutable absl::Mutex mu_;
  std::FILE* file_ ABSL_GUARDED_BY(mu_);
  uint64_t sequence_ ABSL_GUARDED_BY(mu_) = 0;
  // The first write error; once set, the file may end mid-record, so
  // every later append fails with it instead of writing after the tear.
  absl::Status error_ ABSL_GUARDED_BY(mu_);
};

// All complete records of the trace at `path`, in file order. A truncated
// last record ends the trace without an error; a bad header or a
// malformed complete record is DATA_LOSS, a newer version UNIMPLEMENTED.
absl::StatusOr<std::vector<TraceRecord>> ReadTrace(const std::string& path);

// A LocalCache that forwards every call to `inner` and records its traffic
// to `writer`: one lookup record per key of Lookup / LookupBatch, and, on
// a successful Commit, a commit record with the keys staged for that
// episode (the decorator keeps a copy of pending keys until the episode
// commits, aborts, expires or its namespace is dropped). Recording
// failures are logged and never fail the forwarded call. Checkpoint()
// also flushes the trace.
//
// Thread-safety: as Cache. `writer` is shared; others may append to it
// concurrently.
std::unique_ptr<LocalCache> NewTracingCache(std::unique_ptr<LocalCache> inner,
                                            std::shared_ptr<TraceWriter> writer);

}  // namespace actioncache::cache

#endif  // ACTIONCACHE_CACHE_TRACE_H_
