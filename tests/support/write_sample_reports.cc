// write_sample_reports DIR: the evaluation's reports (WriteReports) for
// made-up results (SampleResults), for tests of what reads them.
#include <filesystem>
#include <iostream>

#include "actioncache/experiment/reports.h"
#include "sample_results.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: write_sample_reports DIR\n";
    return 2;
  }
  std::filesystem::create_directories(argv[1]);
  const absl::Status s = actioncache::experiment::WriteReports(
      actioncache::testing::SampleResults(), argv[1]);
  if (!s.ok()) {
    std::cerr << s << "\n";
    return 1;
  }
  return 0;
}
