// The Cache interface's optional methods, for implementations without
// read replicas.
#include "actioncache/cache/cache.h"

namespace actioncache::cache {

absl::StatusOr<ChangeBatch> Cache::ReadChanges(absl::string_view,
                                               absl::string_view,
                                               const ChangeCursor&, int,
                                               absl::Duration) {
  return absl::UnimplementedError("this cache has no change stream");
}

absl::Status Cache::ReportLookups(absl::string_view, absl::string_view,
                                  const std::vector<ReportedLookup>&) {
  return absl::UnimplementedError("this cache takes no lookup reports");
}

}  // namespace actioncache::cache
