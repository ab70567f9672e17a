#include "actioncache/report/table.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"

namespace actioncache::report {
namespace {

constexpr absl::string_view kPlusMinus = "\xC2\xB1";  // U+00B1

// Display width: UTF-8 continuation bytes take no column.
size_t Width(absl::string_view s) {
  return std::count_if(s.begin(), s.end(), [](char c) {
    return (static_cast<unsigned char>(c) & 0xC0) != 0x80;
  });
}

bool IsNumber(absl::string_view s) {
  double unused;
  s = absl::StripAsciiWhitespace(s);
  return !s.empty() && absl::SimpleAtod(s, &unused);
}

std::vector<absl::string_view> SplitPlusMinus(absl::string_view cell) {
  return absl::StrSplit(cell, absl::MaxSplits(kPlusMinus, 1));
}

// "12", "-0.5", "81.7%", "81.7 ± 3.2", "81.7 ± 3.2%".
bool IsNumericCell(absl::string_view cell) {
  if (!cell.empty() && cell.back() == '%') cell.remove_suffix(1);
  const std::vector<absl::string_view> parts = SplitPlusMinus(cell);
  return std::all_of(parts.begin(), parts.end(), IsNumber);
}

bool IsMeanStd(absl::string_view cell) {
  return SplitPlusMinus(cell).size() == 2 && IsNumericCell(cell);
}

std::string MarkdownCell(absl::string_view cell) {
  std::string out;
  for (char c : cell) {
    if (c == '|') {
      out += "\\|";
    } else if (c == '\n' || c == '\r') {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out;
}

struct Layout {
  std::vector<size_t> widths;
  std::vector<bool> right;  // numeric column
};

// `cells[0]` is the header row; it sets widths but not alignment.
Layout ColumnLayout(const std::vector<std::vector<std::string>>& cells) {
  const size_t n = cells[0].size();
  Layout layout{std::vector<size_t>(n, 3), std::vector<bool>(n, false)};
  for (size_t c = 0; c < n; ++c) {  // 3: "---" is the shortest delimiter
    bool any = false, numeric = true;
    for (size_t r = 0; r < cells.size(); ++r) {
      layout.widths[c] = std::max(layout.widths[c], Width(cells[r][c]));
      if (r == 0 || cells[r][c].empty()) continue;
      any = true;
      numeric = numeric && IsNumericCell(cells[r][c]);
    }
    layout.right[c] = any && numeric;
  }
  return layout;
}

std::string Pad(const std::string& cell, size_t width, bool right) {
  const std::string fill(width - std::min(width, Width(cell)), ' ');
  return right ? fill + cell : cell + fill;
}

std::string MarkdownRow(const std::vector<std::string>& cells,
                        const std::vector<size_t>& widths,
                        const std::vector<bool>& right) {
  std::string line = "|";
  for (size_t c = 0; c < cells.size(); ++c) {
    absl::StrAppend(&line, " ", Pad(cells[c], widths[c], right[c]), " |");
  }
  return line + "\n";
}

std::string CsvField(const std::string& field) {
  if (field.find_first_of(",\"\r\n") == std::string::npos) return field;
  std::string out = "\"";
  for (char c : field) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string CsvRecord(const std::vector<std::string>& fields) {
  std::string line;
  for (size_t i = 0; i < fields.size(); ++i) {
    if (i > 0) line += ',';
    line += CsvField(fields[i]);
  }
  return line + "\n";
}

// Columns with a "mean ± std" body cell.
std::vector<bool> MeanStdColumns(
    const std::vector<std::vector<std::string>>& rows, size_t n) {
  std::vector<bool> spread(n, false);
  for (const auto& row : rows) {
    for (size_t c = 0; c < n; ++c) spread[c] = spread[c] || IsMeanStd(row[c]);
  }
  return spread;
}

// `cells` with each spread column's cell split into mean and std (or
// the cell and "" where it is not "mean ± std").
std::vector<std::string> SplitSpreads(const std::vector<std::string>& cells,
                                      const std::vector<bool>& spread) {
  std::vector<std::string> out;
  for (size_t c = 0; c < cells.size(); ++c) {
    if (!spread[c]) {
      out.push_back(cells[c]);
    } else if (!IsMeanStd(cells[c])) {
      out.insert(out.end(), {cells[c], ""});
    } else {
      for (absl::string_view part : SplitPlusMinus(cells[c])) {
        out.emplace_back(absl::StripAsciiWhitespace(part));
      }
    }
  }
  return out;
}

}  // namespace

Table::Table(std::vector<std::string> headers) : headers_(std::move(headers)) {}

absl::Status Table::AddRow(std::vector<std::string> cells) {
  if (cells.size() != headers_.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("row has ", cells.size(), " cells, table has ",
                     headers_.size(), " columns"));
  }
  rows_.push_back(std::move(cells));
  return absl::OkStatus();
}

std::string Table::ToMarkdown() const {
  const size_t n = headers_.size();
  if (n == 0) return "";
  auto escape = [](const std::vector<std::string>& row) {
    std::vector<std::string> out;
    for (const std::string& cell : row) out.push_back(MarkdownCell(cell));
    return out;
  };
  std::vector<std::vector<std::string>> cells = {escape(headers_)};
  for (const auto& row : rows_) cells.push_back(escape(row));
  const Layout layout = ColumnLayout(cells);
  const std::vector<size_t>& widths = layout.widths;
  const std::vector<bool>& right = layout.right;
  std::string out = MarkdownRow(cells[0], widths, right);
  out += "|";
  for (size_t c = 0; c < n; ++c) {
    absl::StrAppend(&out, " ", std::string(widths[c] - 1, '-'),
                    right[c] ? ":" : "-", " |");
  }
  out += "\n";
  for (size_t r = 1; r < cells.size(); ++r) {
    out += MarkdownRow(cells[r], widths, right);
  }
  return out;
}

std::string Table::ToCsv() const {
  const std::vector<bool> spread = MeanStdColumns(rows_, headers_.size());
  std::vector<std::string> headers;
  for (size_t c = 0; c < headers_.size(); ++c) {
    headers.push_back(headers_[c]);
    if (spread[c]) headers.push_back(headers_[c] + " std");
  }
  std::string out = CsvRecord(headers);
  for (const auto& row : rows_) out += CsvRecord(SplitSpreads(row, spread));
  return out;
}

std::string Fixed(double value, int digits) {
  std::string s = absl::StrFormat("%.*f", std::max(0, digits), value);
  if (s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) {
    s.erase(0, 1);
  }
  return s;
}

std::string MeanStd(double mean, double std, int digits) {
  return absl::StrCat(Fixed(mean, digits), " ", kPlusMinus, " ",
                      Fixed(std, digits));
}

std::string Percent(double fraction, int digits) {
  return Fixed(100.0 * fraction, digits) + "%";
}

absl::Status WriteFile(const std::string& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) {
    return absl::ErrnoToStatus(errno, absl::StrCat("cannot open ", path));
  }
  const size_t written = std::fwrite(text.data(), 1, text.size(), f);
  const int write_errno = errno;
  if (std::fclose(f) != 0 || written != text.size()) {
    return absl::ErrnoToStatus(written != text.size() ? write_errno : errno,
                               absl::StrCat("cannot write ", path));
  }
  return absl::OkStatus();
}

}  // namespace actioncache::report
