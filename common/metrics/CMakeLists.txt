# ac_metrics: Prometheus metrics with prometheus-cpp's core (Debian's
# prometheus-cpp-dev), served over HTTP by cpp-httplib (libcpp-httplib-dev):
# the /metrics endpoint and shared buckets.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
add_library(ac_metrics src/metrics_server.cc)
target_include_directories(ac_metrics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ac_metrics PUBLIC prometheus-cpp::core absl::status
  absl::statusor Threads::Threads PRIVATE PkgConfig::HTTPLIB absl::strings)
