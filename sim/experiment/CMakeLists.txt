# ac_experiment: the evaluation protocol through the real services (child
# processes), its reports; the evaluate binary (the demo's main job).
add_library(ac_experiment src/services.cc src/protocol.cc src/replay_study.cc
  src/tables.cc src/reports.cc)
target_include_directories(ac_experiment
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ac_experiment PUBLIC ac_fleet ac_eval ac_report ac_client
  absl::str_format)

add_executable(evaluate evaluate_main.cc)
target_link_libraries(evaluate PRIVATE ac_experiment absl::flags
  absl::flags_parse absl::flags_usage absl::strings)
# The services it starts come from the same build tree.
add_dependencies(evaluate cache_service policy_server)
