# Benchmarks: they report numbers (docs/PERFORMANCE.md), they assert nothing.
if(ACTIONCACHE_BUILD_SERVICES)
  add_executable(cache_lookup_bench cache_lookup_bench.cc lookup_load.cc)
  target_link_libraries(cache_lookup_bench PRIVATE ac_cache ac_cache_grpc
    ac_client ac_rpc ac_rpc_flags absl::flags absl::flags_parse absl::flags_usage
    absl::flags_usage_internal)
  if(TCMALLOC_FOUND)  # as the cache service it hosts
    target_link_libraries(cache_lookup_bench PRIVATE PkgConfig::TCMALLOC)
  endif()
  # Peers measured in the same run, each only where it is installed
  # (libfaiss-dev, libeigen3-dev); the bench builds without them.
  find_package(OpenMP QUIET)  # Debian's static libfaiss needs its runtime
  find_package(faiss CONFIG QUIET)
  if(faiss_FOUND AND OpenMP_CXX_FOUND)
    target_link_libraries(cache_lookup_bench PRIVATE faiss)
    target_compile_definitions(cache_lookup_bench PRIVATE AC_BENCH_FAISS)
  endif()
  if(Eigen3_FOUND)  # found by the top level where installed
    target_link_libraries(cache_lookup_bench PRIVATE Eigen3::Eigen)
    target_compile_definitions(cache_lookup_bench PRIVATE AC_BENCH_EIGEN)
  endif()
endif()

if(ACTIONCACHE_BUILD_SERVICES)
  add_executable(near_cache_bench near_cache_bench.cc)
  target_link_libraries(near_cache_bench PRIVATE ac_cache ac_cache_grpc
    ac_client ac_rpc ac_rpc_flags absl::flags absl::flags_parse)
endif()

add_executable(projection_bench projection_bench.cc)
target_link_libraries(projection_bench PRIVATE ac_engine absl::flags absl::flags_parse)
if(Eigen3_FOUND)  # the peer row: Eigen's sparse matrix times h
  target_link_libraries(projection_bench PRIVATE Eigen3::Eigen)
  target_compile_definitions(projection_bench PRIVATE AC_BENCH_EIGEN)
endif()

if(ACTIONCACHE_WITH_TORCH)
  # The engine alone on any model file: builds without gRPC, so also
  # against a CUDA LibTorch (scripts/gpu_check.sh).
  add_executable(engine_bench engine_bench.cc)
  target_link_libraries(engine_bench PRIVATE ac_engine_torch ac_engine ac_cache
    absl::flags absl::flags_parse absl::synchronization)
endif()

if(ACTIONCACHE_WITH_TORCH AND ACTIONCACHE_BUILD_SERVICES)
  add_executable(make_bench_policy models/make_bench_policy.cc)
  target_link_libraries(make_bench_policy PRIVATE ac_engine_torch
    ${TORCH_LIBRARIES})
  target_include_directories(make_bench_policy PRIVATE ${TORCH_INCLUDE_DIRS})
  add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/bench_policy.pt
    COMMAND make_bench_policy ${CMAKE_CURRENT_BINARY_DIR}/bench_policy.pt
    DEPENDS make_bench_policy COMMENT "bench_policy.pt")
  add_custom_target(bench_policy ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/bench_policy.pt)

  add_executable(predict_bench predict_bench.cc)
  target_link_libraries(predict_bench PRIVATE ac_engine_torch ac_engine
    ac_cache_grpc ac_client ac_rpc ac_rpc_flags absl::flags absl::flags_parse)
  target_compile_definitions(predict_bench PRIVATE
    AC_BENCH_POLICY="${CMAKE_CURRENT_BINARY_DIR}/bench_policy.pt")
  add_dependencies(predict_bench bench_policy)
endif()
