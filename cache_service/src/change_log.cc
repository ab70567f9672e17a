#include "change_log.h"

#include <utility>

namespace actioncache::cache {

ChangeLog::ChangeLog(uint64_t epoch, size_t max_changes, size_t max_bytes)
    : epoch_(epoch), max_changes_(max_changes), max_bytes_(max_bytes) {}

uint64_t ChangeLog::head() const {
  absl::MutexLock lock(&mu_);
  return head_;
}

size_t ChangeLog::Bytes(const NamespaceChange& change) {
  size_t bytes = sizeof(change) + change.removed.size() * sizeof(EntryId);
  for (const ReplicaEntry& e : change.entries) {
    bytes += (e.key.size() + e.value.size()) * sizeof(float);
  }
  return bytes;
}

uint64_t ChangeLog::Append(NamespaceChange change) {
  absl::MutexLock lock(&mu_);
  change.sequence = ++head_;
  bytes_ += Bytes(change);
  kept_.push_back(std::move(change));
  while (kept_.size() > 1 &&
         (kept_.size() > max_changes_ || bytes_ > max_bytes_)) {
    bytes_ -= Bytes(kept_.front());
    kept_.pop_front();
  }
  return head_;
}

std::optional<std::vector<NamespaceChange>> ChangeLog::ReadAfter(
    uint64_t after, size_t max, absl::Duration wait) {
  struct Args {
    ChangeLog* self;
    uint64_t after;
  } args{this, after};
  // Runs under mu_, as absl::Mutex evaluates conditions.
  auto ready = +[](Args* a) ABSL_NO_THREAD_SAFETY_ANALYSIS {
    return a->self->closed_ || a->self->head_ != a->after;
  };
  absl::MutexLock lock(&mu_);
  mu_.AwaitWithTimeout(absl::Condition(ready, &args), wait);
  if (after > head_) return std::nullopt;
  std::vector<NamespaceChange> out;
  if (after == head_) return out;
  // kept_ holds sequences head_ - kept_.size() + 1 .. head_.
  const uint64_t first = head_ - kept_.size() + 1;
  if (after + 1 < first) return std::nullopt;
  for (size_t i = after + 1 - first; i < kept_.size() && out.size() < max; ++i) {
    out.push_back(kept_[i]);
  }
  return out;
}

void ChangeLog::Close() {
  absl::MutexLock lock(&mu_);
  closed_ = true;
}

}  // namespace actioncache::cache
