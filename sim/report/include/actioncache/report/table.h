// Result tables for evaluation programs: one Table, rendered as an aligned
// GitHub Markdown pipe table or as CSV, plus number formatting that keeps
// the two consistent.
//
//   report::Table t({"policy", "hit rate", "success"});
//   RETURN_IF_ERROR(t.AddRow({"lru", report::Percent(0.417, 1),
//                             report::MeanStd(81.7, 3.2, 1)}));
//   RETURN_IF_ERROR(report::WriteFile("results.md", t.ToMarkdown()));
//   RETURN_IF_ERROR(report::WriteFile("results.csv", t.ToCsv()));
//
// Thread-safety: the free functions are pure (WriteFile touches only its
// path); see Table for the class.
#ifndef ACTIONCACHE_REPORT_TABLE_H_
#define ACTIONCACHE_REPORT_TABLE_H_

#include <string>
#include <vector>

#include "absl/status/status.h"

namespace actioncache::report {

// A header row and body rows of text cells, all of the header's width.
//
// Thread-safety: none internal. Const methods may run concurrently with
// each other; AddRow needs exclusive access.
class Table {
 public:
  explicit Table(std::vector<std::string> headers);

  // InvalidArgument unless `cells` has one cell per header.
  absl::Status AddRow(std::vector<std::string> cells);

  size_t num_columns() const { return headers_.size(); }
  size_t num_rows() const { return rows_.size(); }

  // Pipe table, cells padded to the column width (counted in UTF-8 code
  // points). A column whose non-empty body cells are all numeric
  // ("12", "-0.5", "81.7%", "81.7 ± 3.2") is right-aligned, others left.
  // '|' in a cell is escaped, a newline becomes a space. Ends with '\n'.
  std::string ToMarkdown() const;

  // RFC 4180: a field holding ',', '"', CR or LF is quoted and its quotes
  // doubled. Records end with "\n" (not CRLF) so files diff cleanly; RFC
  // readers (Python csv, pandas, spreadsheets) accept both. A column with
  // a "mean ± std" body cell (MeanStd) becomes two: "<header>" with the
  // means and "<header> std" with the stds, so that every field is one
  // number; its other cells ("-") stay in the first, the second empty.
  std::string ToCsv() const;

 private:
  std::vector<std::string> headers_;
  std::vector<std::vector<std::string>> rows_;
};

// `value` with `digits` decimals: Fixed(3.14159, 2) == "3.14". A rounded
// negative zero prints as "0.00"; NaN and infinities as "nan", "inf".
std::string Fixed(double value, int digits);

// "mean ± std", both with `digits` decimals: MeanStd(81.66, 3.21, 1) ==
// "81.7 ± 3.2" (the sign is U+00B1, UTF-8).
std::string MeanStd(double mean, double std, int digits);

// A fraction as a percentage: Percent(0.817, 1) == "81.7%".
std::string Percent(double fraction, int digits);

// Replaces the file at `path` with `text`. The error names the path and
// the system's reason.
absl::Status WriteFile(const std::string& path, const std::string& text);

}  // namespace actioncache::report

#endif  // ACTIONCACHE_REPORT_TABLE_H_
