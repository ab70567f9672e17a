// Recorded traces as replay input: reads a trace file written by
// cache_service --trace_out (format in actioncache/cache/trace.h) and
// turns one namespace's records into the replayer's events.
//
//   ASSIGN_OR_RETURN(std::vector<TraceEvent> events,
//                    LoadTrace("cache.trace", "pi05"));
//   ReplayResult r = Replay(events, events[0].keys[0].size(), options);
//
// Lookups and commits keep their recorded order. Prefill lookups are left
// out: the service answers them with a miss whatever is cached and they
// touch no policy metadata, so they are not hit opportunities. Aborts
// change nothing the replayer models and are left out too.
//
// Thread-safety: a pure function.
#ifndef ACTIONCACHE_EVAL_TRACE_FILE_H_
#define ACTIONCACHE_EVAL_TRACE_FILE_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "actioncache/eval/trace_replay.h"

namespace actioncache::eval {

// The events of namespace `ns`, in file order; empty if it has none.
// INVALID_ARGUMENT if its keys do not all have the same length; read
// errors as from cache::ReadTrace.
// `read_only_lookups` = false leaves out read-only lookups (evaluation
// passes that did not change the cache), keeping the online traffic.
absl::StatusOr<std::vector<TraceEvent>> LoadTrace(const std::string& path,
                                                  const std::string& ns,
                                                  bool read_only_lookups = true);

}  // namespace actioncache::eval

#endif  // ACTIONCACHE_EVAL_TRACE_FILE_H_
