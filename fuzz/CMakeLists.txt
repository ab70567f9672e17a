# libFuzzer targets, clang only (scripts/fuzz.sh builds them with ASan and
# UBSan, the libraries with -fsanitize=fuzzer-no-link for coverage, and
# runs each for a bounded time from its committed corpus fuzz/corpus/).
function(ac_add_fuzzer name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

set(AC_CACHE_SRC ${PROJECT_SOURCE_DIR}/cache_service/src)
ac_add_fuzzer(tensor_fuzzer ac_rpc)
ac_add_fuzzer(observation_fuzzer ac_policy_grpc)
ac_add_fuzzer(jpeg_fuzzer ac_policy_grpc)
ac_add_fuzzer(trace_fuzzer ac_cache)
ac_add_fuzzer(checkpoint_fuzzer ac_cache)
target_include_directories(checkpoint_fuzzer PRIVATE ${AC_CACHE_SRC})
ac_add_fuzzer(proto_convert_fuzzer ac_cache_proto)

# Regenerates the seed corpus (fuzz/corpus/ is its committed output).
add_executable(write_seeds write_seeds.cc)
target_link_libraries(write_seeds PRIVATE ac_cache ac_cache_proto ac_policy_grpc ac_rpc)
target_include_directories(write_seeds PRIVATE ${AC_CACHE_SRC})
