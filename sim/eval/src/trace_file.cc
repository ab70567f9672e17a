#include "actioncache/eval/trace_file.h"

#include "absl/strings/str_cat.h"
#include "actioncache/cache/trace.h"
#include "actioncache/common/status_macros.h"

namespace actioncache::eval {
namespace {

using cache::TraceRecord;
using cache::TraceRecordKind;

// Appends the event `r` contributes, if any.
void AddEvent(TraceRecord& r, bool read_only_lookups,
              std::vector<TraceEvent>& events) {
  if (r.kind == TraceRecordKind::kLookup && !r.prefill &&
      (read_only_lookups || !r.read_only)) {
    events.push_back({TraceEvent::kLookup, {std::move(r.key)}});
  } else if (r.kind == TraceRecordKind::kCommit && !r.keys.empty()) {
    events.push_back({TraceEvent::kCommit, std::move(r.keys)});
  }
}

absl::Status CheckKeyDims(const std::vector<TraceEvent>& events) {
  if (events.empty()) return absl::OkStatus();
  const size_t dim = events[0].keys[0].size();
  for (size_t i = 0; i < events.size(); ++i) {
    for (const std::vector<float>& key : events[i].keys) {
      if (key.size() != dim || dim == 0) {
        return absl::InvalidArgumentError(absl::StrCat(
            "event ", i, " has a key of ", key.size(), " floats; the first "
            "has ", dim));
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<std::vector<TraceEvent>> LoadTrace(const std::string& path,
                                                  const std::string& ns,
                                                  bool read_only_lookups) {
  ASSIGN_OR_RETURN(std::vector<TraceRecord> records, cache::ReadTrace(path));
  std::vector<TraceEvent> events;
  for (TraceRecord& r : records) {
    if (r.ns == ns) AddEvent(r, read_only_lookups, events);
  }
  RETURN_IF_ERROR(CheckKeyDims(events));
  return events;
}

}  // namespace actioncache::eval
