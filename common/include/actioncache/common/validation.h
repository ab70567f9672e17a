// Input checks shared by both services. Each returns INVALID_ARGUMENT with
// a message naming the field, so a bad request never reaches the model or
// the store.
#ifndef ACTIONCACHE_COMMON_VALIDATION_H_
#define ACTIONCACHE_COMMON_VALIDATION_H_

#include <cstddef>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace actioncache {

inline constexpr size_t kMaxNameLength = 64;
inline constexpr size_t kMaxIdLength = 128;

// Namespace and other resource names: 1..64 characters of [A-Za-z0-9._-].
absl::Status ValidateName(absl::string_view field, absl::string_view name);

// Episode, robot and request ids: 1..128 printable ASCII characters.
absl::Status ValidateId(absl::string_view field, absl::string_view id);

// Like ValidateId, but an empty id is accepted (optional idempotency keys).
absl::Status ValidateOptionalId(absl::string_view field, absl::string_view id);

// Every value finite (no NaN, no Inf).
absl::Status ValidateFinite(absl::string_view field, const float* values,
                            size_t n);

}  // namespace actioncache

#endif  // ACTIONCACHE_COMMON_VALIDATION_H_
