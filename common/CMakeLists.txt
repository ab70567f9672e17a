# ac_common: small helpers every component uses (status macros, PRNG,
# clocks, input validation, child processes). No gRPC, no LibTorch.
add_library(ac_common src/validation.cc src/thread_pool.cc src/subprocess.cc
  src/read_file.cc)
target_include_directories(ac_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ac_common PUBLIC
  absl::status absl::statusor absl::strings absl::synchronization absl::time Threads::Threads)

if(ACTIONCACHE_BUILD_SERVICES)
  add_subdirectory(metrics)
  add_subdirectory(rpc)
endif()
