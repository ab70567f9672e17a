# ac_eval: offline evaluation tools (trace replay across replacement
# policies, with an approximate Belady reference; recorded trace files as
# replay input) and the trace_replay binary.
add_library(ac_eval src/trace_replay.cc src/trace_file.cc)
target_include_directories(ac_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ac_eval PUBLIC ac_cache)

add_executable(trace_replay replay_main.cc)
target_link_libraries(trace_replay PRIVATE ac_eval absl::flags
  absl::flags_parse absl::flags_usage absl::strings absl::str_format)
