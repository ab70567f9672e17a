# ac_cache_api: the Cache interface (cache.h, types.h, replica.h), all a
# user of a cache links; no SQLite, no logging.
add_library(ac_cache_api src/types.cc src/cache.cc)
target_include_directories(ac_cache_api
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ac_cache_api
  PUBLIC ac_common absl::status absl::statusor absl::strings absl::time
         absl::span)

# ac_cache: the embedded cache (local_cache.h: namespaces, exact top-1
# index, replacement policies, pending buffers, durable SQLite store, query
# traces). Embeddable: no gRPC.
add_library(ac_cache
  src/ordered_policy.cc
  src/random_policy.cc
  src/flat_index.cc
  src/scan_kernels.cc
  src/half_scan.cc
  src/half_scan_batch.cc
  src/int8_scan.cc src/int8_scan_batch.cc src/int8_scan_index.cc
  src/int8_quantize.cc
  src/sqlite_db.cc
  src/sqlite_schema.cc
  src/sqlite_codec.cc
  src/sqlite_tables.cc
  src/sqlite_provenance.cc
  src/sqlite_store.cc
  src/observed_store.cc
  src/crash_points.cc
  src/checkpoint_codec.cc
  src/namespace_state.cc
  src/namespace_episodes.cc
  src/namespace_provenance.cc
  src/namespace_replica.cc
  src/lookup_rule.cc
  src/change_log.cc
  src/namespace_decide.cc
  src/cache_impl.cc
  src/trace_writer.cc
  src/trace_reader.cc
  src/tracing_cache.cc)
if(ACTIONCACHE_CRASH_POINTS)
  target_compile_definitions(ac_cache PRIVATE ACTIONCACHE_CRASH_POINTS)
endif()
target_include_directories(ac_cache
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ac_cache
  PUBLIC ac_cache_api ac_common absl::status absl::statusor absl::synchronization
         absl::time absl::flat_hash_map absl::strings
  PRIVATE PkgConfig::SQLITE3 ZLIB::ZLIB spdlog::spdlog)

if(ACTIONCACHE_BUILD_SERVICES)
  add_subdirectory(proto_convert)
  add_subdirectory(grpc)
  add_executable(cache_service main.cc)
  target_link_libraries(cache_service PRIVATE ac_cache_grpc ac_rpc ac_rpc_flags
    absl::flags absl::flags_parse absl::flags_usage absl::flags_usage_internal spdlog::spdlog)
  if(TCMALLOC_FOUND)
    target_link_libraries(cache_service PRIVATE PkgConfig::TCMALLOC)
  endif()
endif()

# The scan kernels at -O3 with vectorised reductions (no OpenMP runtime).
set_source_files_properties(src/scan_kernels.cc src/half_scan_batch.cc PROPERTIES
  COMPILE_OPTIONS "-O3;-fopenmp-simd")
