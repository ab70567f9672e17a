// TraceWriter: encodes records in the format documented in trace.h and
// appends them with buffered stdio.
#include <cerrno>
#include <cstring>
#include <limits>

#include "absl/strings/str_cat.h"
#include "actioncache/cache/trace.h"
#include "put_bytes.h"

namespace actioncache::cache {
namespace {

constexpr char kMagic[4] = {'A', 'C', 'T', 'R'};
constexpr uint32_t kVersion = 1;
constexpr uint8_t kReadOnly = 1, kPrefill = 2, kHit = 4;


void PutString(std::string& out, absl::string_view s) {
  Put<uint32_t>(out, static_cast<uint32_t>(s.size()));
  out.append(s.data(), s.size());
}

void PutKey(std::string& out, absl::Span<const float> key) {
  Put<uint32_t>(out, static_cast<uint32_t>(key.size()));
  out.append(reinterpret_cast<const char*>(key.data()),
             key.size() * sizeof(float));
}

absl::Status IoError(absl::string_view what, const std::string& path) {
  return absl::InternalError(
      absl::StrCat(what, " trace ", path, ": ", std::strerror(errno)));
}

}  // namespace

absl::StatusOr<std::unique_ptr<TraceWriter>> TraceWriter::Open(
    const TraceWriterOptions& options) {
  if (options.path.empty()) {
    return absl::InvalidArgumentError("trace path is empty");
  }
  std::FILE* file = std::fopen(options.path.c_str(), "wb");
  if (file == nullptr) return IoError("cannot create", options.path);
  if (options.buffer_bytes > 0) {
    std::setvbuf(file, nullptr, _IOFBF, options.buffer_bytes);
  }
  std::unique_ptr<TraceWriter> writer(
      new TraceWriter(file, options.path, options.clock));
  std::string header(kMagic, sizeof(kMagic));
  Put<uint32_t>(header, kVersion);
  absl::MutexLock lock(&writer->mu_);
  if (std::fwrite(header.data(), 1, header.size(), file) != header.size()) {
    return IoError("cannot write the header of", options.path);
  }
  if (absl::Status s = writer->FlushLocked(); !s.ok()) return s;
  return writer;
}

TraceWriter::TraceWriter(std::FILE* file, std::string path, const Clock* clock)
    : path_(std::move(path)),
      clock_(clock ? clock : &real_clock_),
      file_(file) {}

TraceWriter::~TraceWriter() {
  absl::MutexLock lock(&mu_);
  std::fclose(file_);  // flushes
}

absl::Status TraceWriter::AppendLookup(absl::string_view ns,
                                       const LookupOptions& options,
                                       absl::Span<const float> key,
                                       const LookupResult& result) {
  std::string body;
  body.reserve(1 + 4 + 4 + 8 + 4 + key.size() * sizeof(float));
  Put<uint8_t>(body, (options.read_only ? kReadOnly : 0) |
                         (options.prefill ? kPrefill : 0) |
                         (result.hit ? kHit : 0));
  Put<float>(body, result.similarity);
  Put<float>(body, result.t_hit);
  Put<uint64_t>(body, result.entry_id);
  PutKey(body, key);
  return Append(TraceRecordKind::kLookup, ns, body, /*flush=*/false);
}

absl::Status TraceWriter::AppendCommit(
    absl::string_view ns, absl::string_view episode_id,
    const std::vector<std::vector<float>>& keys) {
  std::string body;
  PutString(body, episode_id);
  Put<uint32_t>(body, static_cast<uint32_t>(keys.size()));
  for (const std::vector<float>& key : keys) PutKey(body, key);
  return Append(TraceRecordKind::kCommit, ns, body, /*flush=*/true);
}

absl::Status TraceWriter::AppendAbort(absl::string_view ns,
                                      absl::string_view episode_id) {
  std::string body;
  PutString(body, episode_id);
  return Append(TraceRecordKind::kAbort, ns, body, /*flush=*/false);
}

absl::Status TraceWriter::Flush() {
  absl::MutexLock lock(&mu_);
  return FlushLocked();
}

uint64_t TraceWriter::records_written() const {
  absl::MutexLock lock(&mu_);
  return sequence_;
}

absl::Status TraceWriter::Append(TraceRecordKind kind, absl::string_view ns,
                                 const std::string& kind_body, bool flush) {
  const size_t body_length = 1 + 8 + 8 + 4 + ns.size() + kind_body.size();
  if (body_length > std::numeric_limits<uint32_t>::max()) {
    return absl::InvalidArgumentError("trace record over 4 GiB");
  }
  std::string head;
  head.reserve(4 + body_length - kind_body.size());
  absl::MutexLock lock(&mu_);
  if (!error_.ok()) return error_;
  Put<uint32_t>(head, static_cast<uint32_t>(body_length));
  Put<uint8_t>(head, static_cast<uint8_t>(kind));
  Put<uint64_t>(head, sequence_ + 1);
  Put<int64_t>(head, absl::ToUnixMicros(clock_->Now()));
  PutString(head, ns);
  if (std::fwrite(head.data(), 1, head.size(), file_) != head.size() ||
      std::fwrite(kind_body.data(), 1, kind_body.size(), file_) !=
          kind_body.size()) {
    error_ = IoError("cannot append to", path_);
    return error_;
  }
  ++sequence_;
  return flush ? FlushLocked() : absl::OkStatus();
}

absl::Status TraceWriter::FlushLocked() {
  if (!error_.ok()) return error_;
  if (std::fflush(file_) != 0) error_ = IoError("cannot flush", path_);
  return error_;
}

}  // namespace actioncache::cache
