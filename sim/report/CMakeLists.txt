# ac_report: results as Markdown tables, CSV files and PNG line and bar
# charts for the evaluation programs. Depends on Abseil and zlib only.
find_package(ZLIB REQUIRED)

add_library(ac_report src/table.cc src/image.cc src/font5x7.cc src/png.cc
  src/ticks.cc src/axis.cc src/chart_frame.cc src/legend.cc src/line_plot.cc
  src/bar_chart.cc)
target_include_directories(ac_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ac_report PUBLIC absl::status absl::statusor
  PRIVATE ac_common absl::strings absl::str_format ZLIB::ZLIB)
