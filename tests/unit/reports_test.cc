// The evaluation's reports written from made-up results: the CSV columns
// that scripts/plot_reports.py reads, mean and std over noise seeds per
// task, and report.md showing the figures the script draws.
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include "actioncache/experiment/reports.h"
#include "gtest/gtest.h"
#include "sample_results.h"

namespace actioncache::experiment {
namespace {

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Line `n` (0: the header) of a CSV file without quoted newlines.
std::string Line(const std::string& path, int n) {
  std::istringstream in(ReadAll(path));
  std::string line;
  for (int i = 0; i <= n && std::getline(in, line); ++i) {
  }
  return line;
}

class ReportsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = ::testing::TempDir() + "/reports_test_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    ASSERT_TRUE(WriteReports(testing::SampleResults(), dir_).ok());
  }
  std::string Csv(const std::string& name) const {
    return dir_ + "/" + name + ".csv";
  }
  std::string dir_;
};

TEST_F(ReportsTest, CsvFilesHaveTheColumnsThePlotsRead) {
  EXPECT_EQ(Line(Csv("replay"), 0),
            "policy,C,T_hit,lookups,hits,hit rate %,mean hit sim");
  EXPECT_EQ(Line(Csv("t_hit_sweep"), 0),
            "keys,C,N_hit,T_hit,SR %,SR % std,hit rate %,hit rate % std,"
            "top-1 sim");
  EXPECT_EQ(Line(Csv("capacity_sweep"), 0),
            "C,N_hit,T_hit,SR %,SR % std,hit rate %,hit rate % std,top-1 sim");
  EXPECT_EQ(Line(Csv("table1_by_task"), 0),
            "Method,task,episodes,SR %,SR % std,hit rate %,hit rate % std");
  EXPECT_EQ(Line(Csv("table1"), 0).rfind("Method,SR %,SR % std,", 0), 0u);
}

TEST_F(ReportsTest, CsvRowsHoldMeanAndStdOverNoiseSeeds) {
  // 3 and 2 of 4 press_button episodes on the two seeds; no lookups.
  EXPECT_EQ(Line(Csv("table1_by_task"), 1),
            "Base NFE=10,press_button,8,62.5,17.7,-,");
  EXPECT_EQ(Line(Csv("table1_by_task"), 2), "Base NFE=10,pick_place,8,75.0,0.0,-,");
  // 9 and 8 of 12 episodes; 50 + 55 + 60 hits of 300 Predicts per seed.
  EXPECT_EQ(Line(Csv("capacity_sweep"), 4),
            "3000,1,0.85,70.8,5.9,55.0,0.0,0.900");
  EXPECT_EQ(Line(Csv("t_hit_sweep"), 1).rfind("encoder outputs,3000,1,0.80,", 0),
            0u);
  EXPECT_EQ(Line(Csv("replay"), 1).rfind("LRU,100,0.80,200,", 0), 0u);
}

TEST_F(ReportsTest, ReportShowsTheFiguresTheScriptDraws) {
  const std::string md = ReadAll(dir_ + "/report.md");
  for (const char* figure : {"replay", "t_hit_sweep", "capacity_sweep",
                             "table1_by_task"}) {
    EXPECT_NE(md.find(std::string("(") + figure + ".png)"), std::string::npos)
        << figure;
    EXPECT_TRUE(std::filesystem::exists(Csv(figure))) << figure;
  }
  EXPECT_NE(md.find("scripts/plot_reports.py"), std::string::npos);
}

}  // namespace
}  // namespace actioncache::experiment
