# ac_eval: offline evaluation tools (trace replay across replacement
# policies, with an approximate Belady reference).
add_library(ac_eval src/trace_replay.cc)
target_include_directories(ac_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ac_eval PUBLIC ac_cache)
