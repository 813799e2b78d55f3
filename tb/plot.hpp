#pragma once
// The charts of `ptp sweep`, `ptp opcount` and `ptp bench`, drawn by gnuplot (Debian package
// gnuplot-nox; docs/dependencies.md) as PNG and SVG: a categorical x axis, a linear or log10 y
// axis, one line with markers per series, a legend, and dashed horizontal reference lines (the
// frame budget). The gnuplot program is kept beside the pictures (NAME.gp, its data inline), so a
// chart can be restyled and redrawn without the run.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace ptp::plot {

using Rgb = std::array<uint8_t, 3>;

struct Series {
  std::string label;
  Rgb colour{0, 0, 0};
  int marker = 0;          // 0 circle, 1 square, 2 triangle, 3 diamond, 4 cross, 5 plus (mod 6)
  std::vector<double> y;   // one value per category; NaN (or <= 0 on a log axis): no point
  // Read from Chart::data_file instead, when set: a gnuplot `using` clause giving the category
  // index and the value, for the rows where the gnuplot condition `where` holds (the rows of the
  // series). y then only tells whether the series has data.
  std::string source, where;
};

struct RefLine {           // drawn dashed across the plot
  double y = 0;
  std::string label;
  Rgb colour{200, 30, 30};
};

struct Chart {
  std::string title, x_label, y_label;
  std::vector<std::string> categories;  // x axis, left to right
  std::vector<Series> series;
  std::vector<RefLine> lines;
  bool log_y = false;
  int width = 960, height = 600;
  std::string data_file;   // a CSV with a header line the series with a `source` read
  std::string data_setup;  // gnuplot commands before the plot (functions the sources call)
};

// The gnuplot program that draws the chart into png_path and svg_path (throws ptp::Error on a
// chart without categories or a bad size).
std::string script(const Chart& c, const std::string& png_path, const std::string& svg_path);

// Draws the chart: PATH (.png) and the same name with .svg, each written whole or not at all, and
// the program as the same name with .gp. Throws ptp::Error naming the problem when gnuplot is
// missing or fails.
void write(const Chart& c, const std::string& png_path);

// The gnuplot command: $PTP_GNUPLOT if set, else "gnuplot" from PATH.
std::string gnuplot_command();
// Throws ptp::Error with the install hint unless gnuplot runs (checked once per process).
void require_gnuplot();

// A compact label: 0, 0.25, 12, 140, 2.5k, 1.3M, 4G.
std::string tick_label(double v);
// A distinguishable colour for series i (a fixed palette, then repeats).
Rgb palette(std::size_t i);

}  // namespace ptp::plot
