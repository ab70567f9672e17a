# ac_test_support: helpers shared by integration tests.
add_library(ac_test_support subprocess.cc)
target_include_directories(ac_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(ac_test_support PUBLIC ac_common absl::status absl::statusor
  absl::strings absl::time GTest::gtest)

# Made-up evaluation results and the reports written from them, for the
# tests of the reports and of scripts/plot_reports.py.
if(TARGET ac_experiment)
  add_library(ac_sample_results sample_results.cc)
  target_include_directories(ac_sample_results PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(ac_sample_results PUBLIC ac_experiment PRIVATE ac_sim
    absl::strings)
  add_executable(write_sample_reports write_sample_reports.cc)
  target_link_libraries(write_sample_reports PRIVATE ac_sample_results)
endif()
