# ac_report: results as Markdown tables and CSV files for the evaluation
# programs (scripts/plot_reports.py draws the figures from the CSV files).
# Depends on Abseil only.
add_library(ac_report src/table.cc)
target_include_directories(ac_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ac_report PUBLIC absl::status
  PRIVATE absl::strings absl::str_format)
