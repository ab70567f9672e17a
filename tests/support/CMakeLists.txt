# ac_test_support: helpers shared by integration tests.
add_library(ac_test_support subprocess.cc)
target_include_directories(ac_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(ac_test_support PUBLIC ac_common absl::status absl::statusor
  absl::strings absl::time GTest::gtest)
