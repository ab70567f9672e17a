// Tests for ac_report: table text as Markdown and CSV, number formatting
// and files.
#include <fstream>
#include <sstream>
#include <string>

#include "actioncache/report/table.h"
#include "gtest/gtest.h"

namespace actioncache::report {
namespace {

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(TableTest, MarkdownIsAlignedWithNumericColumnsRight) {
  Table t({"policy", "hit rate", "success"});
  ASSERT_TRUE(t.AddRow({"lru", "41.7%", MeanStd(81.66, 3.21, 1)}).ok());
  ASSERT_TRUE(t.AddRow({"belady", "100.0%", "9.0 \xC2\xB1 0.5"}).ok());
  EXPECT_EQ(t.ToMarkdown(),
            "| policy | hit rate |    success |\n"
            "| ------ | -------: | ---------: |\n"
            "| lru    |    41.7% | 81.7 \xC2\xB1 3.2 |\n"
            "| belady |   100.0% |  9.0 \xC2\xB1 0.5 |\n");
}

TEST(TableTest, MarkdownEscapesPipesAndKeepsTextLeft) {
  Table t({"a", "b"});
  ASSERT_TRUE(t.AddRow({"x|y", "12"}).ok());
  ASSERT_TRUE(t.AddRow({"z", "n/a"}).ok());
  EXPECT_EQ(t.ToMarkdown(),
            "| a    | b   |\n"
            "| ---- | --- |\n"
            "| x\\|y | 12  |\n"
            "| z    | n/a |\n");
}

TEST(TableTest, RowsMustMatchTheHeader) {
  Table t({"a", "b"});
  EXPECT_EQ(t.AddRow({"1"}).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(t.num_rows(), 0u);
}

TEST(TableTest, CsvQuotesCommasQuotesAndNewlines) {
  Table t({"name", "note"});
  ASSERT_TRUE(t.AddRow({"a,b", "say \"hi\""}).ok());
  ASSERT_TRUE(t.AddRow({"line1\nline2", "plain"}).ok());
  ASSERT_TRUE(t.AddRow({"cr\r", ""}).ok());
  EXPECT_EQ(t.ToCsv(),
            "name,note\n"
            "\"a,b\",\"say \"\"hi\"\"\"\n"
            "\"line1\nline2\",plain\n"
            "\"cr\r\",\n");
}

TEST(TableTest, CsvSplitsMeanStdColumnsIntoTwo) {
  Table t({"method", "SR %", "hit rate %"});
  ASSERT_TRUE(t.AddRow({"base", MeanStd(81.66, 3.21, 1), "-"}).ok());
  ASSERT_TRUE(t.AddRow({"cache", "9.0 \xC2\xB1 0.5", MeanStd(40, 1, 1)}).ok());
  EXPECT_EQ(t.ToCsv(),
            "method,SR %,SR % std,hit rate %,hit rate % std\n"
            "base,81.7,3.2,-,\n"
            "cache,9.0,0.5,40.0,1.0\n");
  // Markdown keeps one column.
  EXPECT_NE(t.ToMarkdown().find("81.7 \xC2\xB1 3.2"), std::string::npos);
}

TEST(TableTest, FormatsNumbers) {
  EXPECT_EQ(Fixed(3.14159, 2), "3.14");
  EXPECT_EQ(Fixed(-0.004, 2), "0.00");
  EXPECT_EQ(Fixed(2.5, 0), "2");  // round half to even, as printf
  EXPECT_EQ(MeanStd(81.66, 3.21, 1), "81.7 \xC2\xB1 3.2");
  EXPECT_EQ(Percent(0.817, 1), "81.7%");
}

TEST(TableTest, WriteFileReplacesAndReportsErrors) {
  const std::string path = ::testing::TempDir() + "/report_table.md";
  ASSERT_TRUE(WriteFile(path, "first, longer").ok());
  ASSERT_TRUE(WriteFile(path, "second").ok());
  EXPECT_EQ(ReadAll(path), "second");
  const absl::Status bad = WriteFile("/nonexistent-dir/x.md", "x");
  EXPECT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("/nonexistent-dir/x.md"), std::string::npos);
}

}  // namespace
}  // namespace actioncache::report
