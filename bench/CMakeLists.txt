# Benchmarks: they report numbers (docs/PERFORMANCE.md), they assert nothing.
if(ACTIONCACHE_BUILD_SERVICES)
  add_executable(cache_lookup_bench cache_lookup_bench.cc)
  target_link_libraries(cache_lookup_bench PRIVATE ac_cache ac_cache_grpc
    ac_client ac_rpc absl::flags absl::flags_parse absl::flags_usage
    absl::flags_usage_internal)
endif()

add_executable(projection_bench projection_bench.cc)
target_link_libraries(projection_bench PRIVATE ac_engine absl::flags absl::flags_parse)
