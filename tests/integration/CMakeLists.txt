# Integration tests: the real binaries on 127.0.0.1, driven over gRPC.
add_library(ac_cache_service_process cache_service_process.cc)
target_link_libraries(ac_cache_service_process PUBLIC ac_client ac_test_support)
target_compile_definitions(ac_cache_service_process PRIVATE
  AC_CACHE_SERVICE_BIN="$<TARGET_FILE:cache_service>")
add_dependencies(ac_cache_service_process cache_service)

ac_add_test(cache_service_integration_test
  SOURCES cache_service_integration_test.cc
  LIBS ac_cache_service_process ac_client LABELS integration)
ac_add_test(cache_service_crash_test
  SOURCES cache_service_crash_test.cc
  LIBS ac_cache_service_process ac_client LABELS integration)
