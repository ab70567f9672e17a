// Tests for ac_report: table text, ticks, the font, and PNG files read
// back byte by byte (chunk CRCs, inflated scanlines, pixels).
#include <zlib.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "actioncache/report/image.h"
#include "actioncache/report/plot.h"
#include "actioncache/report/png.h"
#include "actioncache/report/table.h"
#include "actioncache/report/ticks.h"
#include "gtest/gtest.h"

namespace actioncache::report {
namespace {

// ---- A minimal PNG reader for what EncodePng writes. ----

uint32_t U32(const std::string& s, size_t at) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v = (v << 8) | static_cast<uint8_t>(s[at + i]);
  return v;
}

struct Decoded {
  int width = 0, height = 0;
  std::vector<std::string> chunk_types;
  std::vector<uint8_t> rgb;
  Rgb At(int x, int y) const {
    const size_t i = (static_cast<size_t>(y) * width + x) * 3;
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
  }
};

// Checks the signature, every chunk's CRC and the IDAT size; fills `out`.
void DecodePng(const std::string& png, Decoded* out) {
  ASSERT_GE(png.size(), 8u);
  ASSERT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  std::string idat;
  for (size_t at = 8; at < png.size();) {
    ASSERT_LE(at + 12, png.size());
    const uint32_t length = U32(png, at);
    ASSERT_LE(at + 12 + length, png.size());
    const std::string body = png.substr(at + 4, 4 + length);
    const uLong crc =
        crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(body.data()),
              static_cast<uInt>(body.size()));
    EXPECT_EQ(U32(png, at + 8 + length), static_cast<uint32_t>(crc))
        << "CRC of chunk " << body.substr(0, 4);
    out->chunk_types.push_back(body.substr(0, 4));
    if (body.substr(0, 4) == "IHDR") {
      ASSERT_EQ(length, 13u);
      out->width = static_cast<int>(U32(body, 4));
      out->height = static_cast<int>(U32(body, 8));
      EXPECT_EQ(body.substr(12), std::string("\x08\x02\x00\x00\x00", 5));
    }
    if (body.substr(0, 4) == "IDAT") idat += body.substr(4);
    at += 12 + length;
  }
  EXPECT_EQ(out->chunk_types,
            (std::vector<std::string>{"IHDR", "IDAT", "IEND"}));
  const size_t row = 1 + 3 * static_cast<size_t>(out->width);
  std::vector<uint8_t> raw(row * out->height + 16);
  uLongf size = raw.size();
  ASSERT_EQ(
      uncompress(raw.data(), &size, reinterpret_cast<const Bytef*>(idat.data()),
                 idat.size()),
      Z_OK);
  ASSERT_EQ(size, row * out->height);
  for (int y = 0; y < out->height; ++y) {
    ASSERT_EQ(raw[y * row], 0) << "filter type of row " << y;
    out->rgb.insert(out->rgb.end(), raw.begin() + y * row + 1,
                    raw.begin() + (y + 1) * row);
  }
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Pixels of `color` in rows [y0, y1).
int CountColor(const Decoded& d, Rgb color, int y0, int y1) {
  int n = 0;
  for (int y = y0; y < y1; ++y) {
    for (int x = 0; x < d.width; ++x) n += d.At(x, y) == color;
  }
  return n;
}

// ---- Tables ----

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

// ---- Ticks ----

bool IsNiceStep(double step) {
  const double mantissa = step / std::pow(10.0, std::floor(std::log10(step)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (std::abs(mantissa - m) < 1e-9) return true;
  }
  return false;
}

TEST(TicksTest, NiceTicksAreEvenNiceAndCoverTheRange) {
  const double ranges[][2] = {{0, 0.87},       {-3.2, 17}, {1234, 98765},
                              {0.001, 0.0042}, {5, 5},     {-1, -0.2}};
  for (const auto& r : ranges) {
    SCOPED_TRACE(testing::Message() << r[0] << ".." << r[1]);
    const std::vector<double> t = NiceTicks(r[0], r[1]);
    ASSERT_GE(t.size(), 3u);
    EXPECT_LE(t.size(), 11u);
    const double step = t[1] - t[0];
    EXPECT_TRUE(IsNiceStep(step)) << step;
    for (size_t i = 1; i < t.size(); ++i) {
      EXPECT_NEAR(t[i] - t[i - 1], step, 1e-9 * step);
    }
    EXPECT_LE(t.front(), r[0]);
    EXPECT_GE(t.back(), r[1]);
    if (r[0] == r[1]) continue;         // widened around the value
    EXPECT_GT(t.front(), r[0] - step);  // no spare tick below
    EXPECT_LT(t.back(), r[1] + step);
  }
  const std::vector<double> t = NiceTicks(0, 0.87);
  ASSERT_EQ(t.size(), 6u);
  for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(t[i], 0.2 * i);
}

TEST(TicksTest, LogTicksAndLabels) {
  EXPECT_EQ(LogTicks(3, 2000), (std::vector<double>{1, 10, 100, 1000, 10000}));
  EXPECT_EQ(LogTicks(3, 40), (std::vector<double>{2, 5, 10, 20, 50}));
  EXPECT_EQ(FormatTick(0.6000000000000001, 0.2), "0.6");
  EXPECT_EQ(FormatTick(15, 5), "15");
  EXPECT_EQ(FormatTick(0.05, 0.05), "0.05");
  EXPECT_EQ(FormatTick(1e-17, 0.2), "0");
  EXPECT_EQ(FormatTick(2e6, 1e6), "2e6");
}

// ---- Image and font ----

TEST(ImageTest, EveryPrintableGlyphDrawsAndDiffers) {
  std::set<std::vector<uint8_t>> bitmaps;
  for (char c = 33; c <= 126; ++c) {
    Image img(Image::kAdvance, Image::TextHeight());
    img.DrawText(0, 0, std::string(1, c), kBlack);
    EXPECT_NE(img.pixels(), Image(img.width(), img.height()).pixels())
        << "glyph '" << c << "' is blank";
    bitmaps.insert(img.pixels());
  }
  EXPECT_EQ(bitmaps.size(), 94u);
  EXPECT_EQ(Image::TextWidth("ab"), 11);
  EXPECT_EQ(Image::TextWidth("\xC2\xB1"), 5);  // one glyph
}

TEST(ImageTest, VerticalTextStaysInItsTurnedBox) {
  Image img(20, 40);
  img.DrawText(2, 3, "Ayb%", kBlack, 1, /*vertical=*/true);
  int x0 = 99, x1 = -1, y0 = 99, y1 = -1;
  for (int y = 0; y < img.height(); ++y) {
    for (int x = 0; x < img.width(); ++x) {
      if (img.Get(x, y) == kWhite) continue;
      x0 = std::min(x0, x), x1 = std::max(x1, x);
      y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
  }
  EXPECT_EQ(x0, 2);
  EXPECT_EQ(x1, 2 + Image::TextHeight() - 1);
  EXPECT_EQ(y0, 3);
  EXPECT_EQ(y1, 3 + Image::TextWidth("Ayb%") - 1);
}

TEST(ImageTest, LinesIncludeEndpointsAndClip) {
  Image img(10, 10);
  img.DrawLine(1, 1, 8, 5, kBlack);
  EXPECT_EQ(img.Get(1, 1), kBlack);
  EXPECT_EQ(img.Get(8, 5), kBlack);
  img.DrawLine(-5, 9, 20, 9, Rgb{1, 2, 3}, 3);  // partly outside
  EXPECT_EQ(img.Get(0, 8), (Rgb{1, 2, 3}));
  img.FillRect(-3, -3, 5, 5, Rgb{9, 9, 9});
  EXPECT_EQ(img.Get(1, 1), (Rgb{9, 9, 9}));
  EXPECT_EQ(img.Get(2, 0), kWhite);
}

// ---- PNG ----

TEST(PngTest, RoundTripsPixels) {
  Image img(3, 2);
  img.Set(0, 0, {255, 0, 0});
  img.Set(2, 1, {0, 0, 255});
  absl::StatusOr<std::string> png = EncodePng(img);
  ASSERT_TRUE(png.ok()) << png.status();
  Decoded d;
  ASSERT_NO_FATAL_FAILURE(DecodePng(*png, &d));
  EXPECT_EQ(d.width, 3);
  EXPECT_EQ(d.height, 2);
  EXPECT_EQ(d.rgb, img.pixels());
  EXPECT_FALSE(EncodePng(Image(0, 5)).ok());
}

// Data in the lower third of the plot; the top half holds only the title
// and the legend.
LinePlot LowPlot() {
  LinePlot plot;
  plot.title = "Hit rate (%) vs episodes";
  plot.x_label = "episode_index";
  plot.y_label = "hit rate";
  plot.y_min = 0;
  plot.y_max = 1;
  plot.series.push_back(
      {"LRU", {0, 25, 50, 75, 100}, {0.1, 0.15, 0.2, 0.25, 0.3}});
  plot.series.push_back({"Belady (ref.)", {0, 50, 100}, {0.05, 0.1, 0.12}});
  return plot;
}

TEST(PlotTest, LinePlotPngHasLinesAndLegend) {
  const std::string path = ::testing::TempDir() + "/report_line_plot.png";
  ASSERT_TRUE(WritePlotPng(path, LowPlot(), 640, 420).ok());
  Decoded d;
  ASSERT_NO_FATAL_FAILURE(DecodePng(ReadAll(path), &d));
  ASSERT_EQ(d.width, 640);
  ASSERT_EQ(d.height, 420);
  EXPECT_EQ(d.At(0, 0), kWhite);
  // The LRU line crosses the middle column in the lower half.
  bool crossed = false;
  for (int y = d.height / 2; y < d.height; ++y) {
    crossed = crossed || d.At(d.width / 2, y) == SeriesColor(0);
  }
  EXPECT_TRUE(crossed);
  // Legend keys: both colours in the top half, where no data is.
  EXPECT_GT(CountColor(d, SeriesColor(0), 0, d.height / 2), 20);
  EXPECT_GT(CountColor(d, SeriesColor(1), 0, d.height / 2), 20);
  EXPECT_GT(CountColor(d, kBlack, 0, 40), 50);  // title text
}

TEST(PlotTest, BarChartPngHasBarsAndLegend) {
  BarChart chart;
  chart.title = "Success rate per configuration";
  chart.y_label = "success rate";
  chart.categories = {"no cache", "T_hit=0.85", "T_hit=0.95"};
  chart.series = {{"press_button", {0.5, 0.45, 0.4}},
                  {"drawer", {0.3, 0.35, std::nan("")}}};
  chart.y_min = 0;
  chart.y_max = 1;
  const std::string path = ::testing::TempDir() + "/report_bar_chart.png";
  ASSERT_TRUE(WriteBarChartPng(path, chart).ok());
  Decoded d;
  ASSERT_NO_FATAL_FAILURE(DecodePng(ReadAll(path), &d));
  ASSERT_EQ(d.width, 640);
  ASSERT_EQ(d.height, 420);
  EXPECT_GT(CountColor(d, SeriesColor(0), d.height / 2, d.height), 3000);
  EXPECT_GT(CountColor(d, SeriesColor(1), d.height / 2, d.height), 1000);
  EXPECT_GT(CountColor(d, SeriesColor(0), 0, d.height / 2), 50);  // legend
  EXPECT_GT(CountColor(d, SeriesColor(1), 0, d.height / 2), 50);
}

TEST(PlotTest, RejectsBadInput) {
  LinePlot plot = LowPlot();
  EXPECT_FALSE(RenderLinePlot(plot, 100, 100).ok());
  plot.y_min = 2;
  EXPECT_FALSE(RenderLinePlot(plot).ok());
  plot = LowPlot();
  plot.series[0].y.pop_back();
  EXPECT_FALSE(RenderLinePlot(plot).ok());
  plot = LowPlot();
  plot.x_log = true;  // x = 0 is in the data
  EXPECT_FALSE(RenderLinePlot(plot).ok());
  BarChart chart;
  chart.categories = {"a", "b"};
  chart.series = {{"s", {1}}};
  EXPECT_FALSE(RenderBarChart(chart).ok());
}

// Realistic charts for looking at; written to report_sample_*.png.
TEST(PlotTest, WritesSampleCharts) {
  LinePlot plot;
  plot.title = "Cache hit rate vs episodes (capacity C=100)";
  plot.x_label = "episodes committed";
  plot.y_label = "hit rate (%)";
  plot.x_log = true;
  const char* names[] = {"LRU",    "LFU",           "FIFO",
                         "Random", "Belady_approx", "no-cache"};
  for (int k = 0; k < 6; ++k) {
    Series s{names[k], {}, {}};
    for (int e = 1; e <= 512; e *= 2) {
      s.x.push_back(e);
      s.y.push_back(k == 5 ? 0 : 90 * (1 - std::exp(-e / (40.0 + 30 * k))));
    }
    plot.series.push_back(s);
  }
  const std::string dir = ::testing::TempDir();
  ASSERT_TRUE(WritePlotPng(dir + "/report_sample_plot.png", plot).ok());
  BarChart chart;
  chart.title = "Success rate per configuration";
  chart.y_label = "success (%)";
  chart.categories = {"baseline", "T_hit=0.80", "T_hit=0.85", "T_hit=0.90",
                      "N_hit=2"};
  chart.series = {{"press_button", {92, 88, 90, 91, 93}},
                  {"pick_place", {81.7, 70.2, 78.5, 80.1, 82}},
                  {"drawer", {75, 60.5, 71, 74, 76.3}}};
  ASSERT_TRUE(WriteBarChartPng(dir + "/report_sample_bars.png", chart).ok());
}

}  // namespace
}  // namespace actioncache::report
