// Early-return helpers for absl::Status and absl::StatusOr<T>.
//
//   absl::Status Load() {
//     RETURN_IF_ERROR(Open());
//     ASSIGN_OR_RETURN(auto rows, ReadRows());
//     ...
//   }
#ifndef ACTIONCACHE_COMMON_STATUS_MACROS_H_
#define ACTIONCACHE_COMMON_STATUS_MACROS_H_

#include "absl/status/status.h"
#include "absl/status/statusor.h"

#define AC_STATUS_CONCAT_INNER_(a, b) a##b
#define AC_STATUS_CONCAT_(a, b) AC_STATUS_CONCAT_INNER_(a, b)

#define RETURN_IF_ERROR(expr)                   \
  do {                                          \
    ::absl::Status _ac_status = (expr);         \
    if (!_ac_status.ok()) return _ac_status;    \
  } while (0)

#define ASSIGN_OR_RETURN_IMPL_(tmp, lhs, expr) \
  auto tmp = (expr);                           \
  if (!tmp.ok()) return tmp.status();          \
  lhs = std::move(tmp).value()

#define ASSIGN_OR_RETURN(lhs, expr) \
  ASSIGN_OR_RETURN_IMPL_(AC_STATUS_CONCAT_(_ac_statusor_, __LINE__), lhs, expr)

#endif  // ACTIONCACHE_COMMON_STATUS_MACROS_H_
