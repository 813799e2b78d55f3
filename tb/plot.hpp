#pragma once
// A small chart rasteriser for `ptp sweep` (no plotting library): categorical x axis, linear or
// log10 y axis with numbered ticks (a built-in 5x7 bitmap font), one polyline with markers per
// series, a legend, and dashed horizontal reference lines (the frame budget).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "tb/image.hpp"

namespace ptp::plot {

using Rgb = std::array<uint8_t, 3>;

struct Series {
  std::string label;
  Rgb colour{0, 0, 0};
  int marker = 0;          // 0 circle, 1 square, 2 triangle, 3 diamond, 4 cross, 5 plus (mod 6)
  std::vector<double> y;   // one value per category; NaN (or <= 0 on a log axis): no point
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
};

// The picture (throws ptp::Error on a chart without categories or a bad size).
Image render(const Chart& c);
// render() then write_png (atomic).
void write(const Chart& c, const std::string& path);

// Axis helpers, exposed for the tests.
// "Nice" linear ticks (1, 2, 2.5, 5 x 10^k steps) covering [lo, hi]; at least two.
std::vector<double> nice_ticks(double lo, double hi, int target = 6);
// A compact label: 0, 0.25, 12, 140, 2.5k, 1.3M, 4G.
std::string tick_label(double v);
// Pixel width of text at a scale (6 px per character at scale 1, 7 px tall).
int text_width(const std::string& s, int scale = 1);
// A distinguishable colour for series i (a fixed palette, then repeats).
Rgb palette(std::size_t i);

}  // namespace ptp::plot
