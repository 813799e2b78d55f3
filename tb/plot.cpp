#include "tb/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "models/util/error.hpp"

namespace ptp::plot {

namespace {
// The classic 5x7 font, ASCII 32..126: five column bytes per glyph, bit 0 the top row.
const uint8_t FONT[95][5] = {
    {0x00, 0x00, 0x00, 0x00, 0x00}, {0x00, 0x00, 0x5F, 0x00, 0x00}, {0x00, 0x07, 0x00, 0x07, 0x00},
    {0x14, 0x7F, 0x14, 0x7F, 0x14}, {0x24, 0x2A, 0x7F, 0x2A, 0x12}, {0x23, 0x13, 0x08, 0x64, 0x62},
    {0x36, 0x49, 0x55, 0x22, 0x50}, {0x00, 0x05, 0x03, 0x00, 0x00}, {0x00, 0x1C, 0x22, 0x41, 0x00},
    {0x00, 0x41, 0x22, 0x1C, 0x00}, {0x08, 0x2A, 0x1C, 0x2A, 0x08}, {0x08, 0x08, 0x3E, 0x08, 0x08},
    {0x00, 0x50, 0x30, 0x00, 0x00}, {0x08, 0x08, 0x08, 0x08, 0x08}, {0x00, 0x60, 0x60, 0x00, 0x00},
    {0x20, 0x10, 0x08, 0x04, 0x02}, {0x3E, 0x51, 0x49, 0x45, 0x3E}, {0x00, 0x42, 0x7F, 0x40, 0x00},
    {0x42, 0x61, 0x51, 0x49, 0x46}, {0x21, 0x41, 0x45, 0x4B, 0x31}, {0x18, 0x14, 0x12, 0x7F, 0x10},
    {0x27, 0x45, 0x45, 0x45, 0x39}, {0x3C, 0x4A, 0x49, 0x49, 0x30}, {0x01, 0x71, 0x09, 0x05, 0x03},
    {0x36, 0x49, 0x49, 0x49, 0x36}, {0x06, 0x49, 0x49, 0x29, 0x1E}, {0x00, 0x36, 0x36, 0x00, 0x00},
    {0x00, 0x56, 0x36, 0x00, 0x00}, {0x00, 0x08, 0x14, 0x22, 0x41}, {0x14, 0x14, 0x14, 0x14, 0x14},
    {0x41, 0x22, 0x14, 0x08, 0x00}, {0x02, 0x01, 0x51, 0x09, 0x06}, {0x32, 0x49, 0x79, 0x41, 0x3E},
    {0x7E, 0x11, 0x11, 0x11, 0x7E}, {0x7F, 0x49, 0x49, 0x49, 0x36}, {0x3E, 0x41, 0x41, 0x41, 0x22},
    {0x7F, 0x41, 0x41, 0x22, 0x1C}, {0x7F, 0x49, 0x49, 0x49, 0x41}, {0x7F, 0x09, 0x09, 0x01, 0x01},
    {0x3E, 0x41, 0x41, 0x51, 0x32}, {0x7F, 0x08, 0x08, 0x08, 0x7F}, {0x00, 0x41, 0x7F, 0x41, 0x00},
    {0x20, 0x40, 0x41, 0x3F, 0x01}, {0x7F, 0x08, 0x14, 0x22, 0x41}, {0x7F, 0x40, 0x40, 0x40, 0x40},
    {0x7F, 0x02, 0x04, 0x02, 0x7F}, {0x7F, 0x04, 0x08, 0x10, 0x7F}, {0x3E, 0x41, 0x41, 0x41, 0x3E},
    {0x7F, 0x09, 0x09, 0x09, 0x06}, {0x3E, 0x41, 0x51, 0x21, 0x5E}, {0x7F, 0x09, 0x19, 0x29, 0x46},
    {0x46, 0x49, 0x49, 0x49, 0x31}, {0x01, 0x01, 0x7F, 0x01, 0x01}, {0x3F, 0x40, 0x40, 0x40, 0x3F},
    {0x1F, 0x20, 0x40, 0x20, 0x1F}, {0x7F, 0x20, 0x18, 0x20, 0x7F}, {0x63, 0x14, 0x08, 0x14, 0x63},
    {0x03, 0x04, 0x78, 0x04, 0x03}, {0x61, 0x51, 0x49, 0x45, 0x43}, {0x00, 0x00, 0x7F, 0x41, 0x41},
    {0x02, 0x04, 0x08, 0x10, 0x20}, {0x41, 0x41, 0x7F, 0x00, 0x00}, {0x04, 0x02, 0x01, 0x02, 0x04},
    {0x40, 0x40, 0x40, 0x40, 0x40}, {0x00, 0x01, 0x02, 0x04, 0x00}, {0x20, 0x54, 0x54, 0x54, 0x78},
    {0x7F, 0x48, 0x44, 0x44, 0x38}, {0x38, 0x44, 0x44, 0x44, 0x20}, {0x38, 0x44, 0x44, 0x48, 0x7F},
    {0x38, 0x54, 0x54, 0x54, 0x18}, {0x08, 0x7E, 0x09, 0x01, 0x02}, {0x08, 0x14, 0x54, 0x54, 0x3C},
    {0x7F, 0x08, 0x04, 0x04, 0x78}, {0x00, 0x44, 0x7D, 0x40, 0x00}, {0x20, 0x40, 0x44, 0x3D, 0x00},
    {0x00, 0x7F, 0x10, 0x28, 0x44}, {0x00, 0x41, 0x7F, 0x40, 0x00}, {0x7C, 0x04, 0x18, 0x04, 0x78},
    {0x7C, 0x08, 0x04, 0x04, 0x78}, {0x38, 0x44, 0x44, 0x44, 0x38}, {0x7C, 0x14, 0x14, 0x14, 0x08},
    {0x08, 0x14, 0x14, 0x18, 0x7C}, {0x7C, 0x08, 0x04, 0x04, 0x08}, {0x48, 0x54, 0x54, 0x54, 0x20},
    {0x04, 0x3F, 0x44, 0x40, 0x20}, {0x3C, 0x40, 0x40, 0x20, 0x7C}, {0x1C, 0x20, 0x40, 0x20, 0x1C},
    {0x3C, 0x40, 0x30, 0x40, 0x3C}, {0x44, 0x28, 0x10, 0x28, 0x44}, {0x0C, 0x50, 0x50, 0x50, 0x3C},
    {0x44, 0x64, 0x54, 0x4C, 0x44}, {0x00, 0x08, 0x36, 0x41, 0x00}, {0x00, 0x00, 0x7F, 0x00, 0x00},
    {0x00, 0x41, 0x36, 0x08, 0x00}, {0x08, 0x04, 0x08, 0x10, 0x08}};

const Rgb BLACK{0, 0, 0}, GRID{225, 225, 225}, AXIS{60, 60, 60};

struct Canvas {
  Image img;
  Canvas(int w, int h) {
    img.width = w;
    img.height = h;
    img.rgb.assign(std::size_t(w) * h * 3, 255);
  }
  void px(int x, int y, const Rgb& c) {
    if (x < 0 || y < 0 || x >= img.width || y >= img.height) return;
    uint8_t* p = &img.rgb[(std::size_t(y) * img.width + x) * 3];
    p[0] = c[0], p[1] = c[1], p[2] = c[2];
  }
  void rect(int x0, int y0, int x1, int y1, const Rgb& c) {  // filled, inclusive
    for (int y = std::min(y0, y1); y <= std::max(y0, y1); ++y)
      for (int x = std::min(x0, x1); x <= std::max(x0, x1); ++x) px(x, y, c);
  }
  void frame(int x0, int y0, int x1, int y1, const Rgb& c) {
    rect(x0, y0, x1, y0, c), rect(x0, y1, x1, y1, c), rect(x0, y0, x0, y1, c), rect(x1, y0, x1, y1, c);
  }
  // Bresenham with a square pen of `thick` pixels; dash > 0: on for dash pixels, off for dash.
  void line(int x0, int y0, int x1, int y1, const Rgb& c, int thick = 1, int dash = 0) {
    const int dx = std::abs(x1 - x0), sx = x0 < x1 ? 1 : -1;
    const int dy = -std::abs(y1 - y0), sy = y0 < y1 ? 1 : -1;
    int err = dx + dy, step = 0;
    for (;;) {
      if (dash <= 0 || (step / dash) % 2 == 0)
        rect(x0 - (thick - 1) / 2, y0 - (thick - 1) / 2, x0 + thick / 2, y0 + thick / 2, c);
      ++step;
      if (x0 == x1 && y0 == y1) break;
      const int e2 = 2 * err;
      if (e2 >= dy) err += dy, x0 += sx;
      if (e2 <= dx) err += dx, y0 += sy;
    }
  }
  void text(int x, int y, const std::string& s, const Rgb& c, int scale = 1) {
    for (char ch : s) {
      const int g = (ch >= 32 && ch <= 126) ? ch - 32 : '?' - 32;
      for (int col = 0; col < 5; ++col)
        for (int row = 0; row < 7; ++row)
          if (FONT[g][col] >> row & 1) rect(x + col * scale, y + row * scale, x + col * scale + scale - 1,
                                            y + row * scale + scale - 1, c);
      x += 6 * scale;
    }
  }
  // Reads bottom to top (rotated 90 degrees counter-clockwise); (x, y) is the top-left of the box.
  void text_up(int x, int y, const std::string& s, const Rgb& c) {
    int yy = y + text_width(s) - 1;
    for (char ch : s) {
      const int g = (ch >= 32 && ch <= 126) ? ch - 32 : '?' - 32;
      for (int col = 0; col < 5; ++col)
        for (int row = 0; row < 7; ++row)
          if (FONT[g][col] >> row & 1) px(x + row, yy - col, c);
      yy -= 6;
    }
  }
  void marker(int x, int y, int kind, const Rgb& c) {
    const int r = 4;
    switch (((kind % 6) + 6) % 6) {
      case 0:
        for (int dy = -r; dy <= r; ++dy)
          for (int dx = -r; dx <= r; ++dx)
            if (dx * dx + dy * dy <= r * r + 1) px(x + dx, y + dy, c);
        break;
      case 1: rect(x - r + 1, y - r + 1, x + r - 1, y + r - 1, c); break;
      case 2:
        for (int dy = -r; dy <= r; ++dy) {
          const int half = (dy + r) / 2;
          rect(x - half, y + dy, x + half, y + dy, c);
        }
        break;
      case 3:
        for (int dy = -r; dy <= r; ++dy) rect(x - (r - std::abs(dy)), y + dy, x + (r - std::abs(dy)), y + dy, c);
        break;
      case 4: line(x - r, y - r, x + r, y + r, c, 2), line(x - r, y + r, x + r, y - r, c, 2); break;
      default: rect(x - r, y - 1, x + r, y, c), rect(x - 1, y - r, x, y + r, c); break;
    }
  }
};
}  // namespace

int text_width(const std::string& s, int scale) { return s.empty() ? 0 : int(s.size()) * 6 * scale - scale; }

Rgb palette(std::size_t i) {
  static const Rgb P[] = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44},  {148, 103, 189}, {140, 86, 75},
                          {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}, {0, 0, 0}};
  return P[i % (sizeof P / sizeof P[0])];
}

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) throw Error("plot: non-finite axis range");
  if (hi < lo) std::swap(lo, hi);
  if (hi == lo) hi = lo + (lo == 0 ? 1.0 : std::abs(lo) * 0.1);
  const double raw = (hi - lo) / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  std::vector<double> t;
  const double first = std::floor(lo / step + 1e-9) * step;
  for (double v = first; v < hi + step * 0.999; v += step) t.push_back(std::abs(v) < step * 1e-9 ? 0.0 : v);
  if (t.size() < 2) t.push_back(t.back() + step);
  return t;
}

std::string tick_label(double v) {
  char buf[32];
  const double a = std::abs(v);
  const char* suffix = "";
  double s = v;
  if (a >= 1e9) s = v / 1e9, suffix = "G";
  else if (a >= 1e6) s = v / 1e6, suffix = "M";
  else if (a >= 1e4) s = v / 1e3, suffix = "k";
  std::snprintf(buf, sizeof buf, *suffix ? "%.3g%s" : "%.4g%s", s, suffix);  // 1000, not 1e+03
  return buf;
}

Image render(const Chart& c) {
  if (c.categories.empty()) throw Error("plot '" + c.title + "': no categories on the x axis");
  if (c.width < 200 || c.height < 150 || c.width > 8000 || c.height > 8000)
    throw Error("plot '" + c.title + "': size out of range");
  Canvas cv(c.width, c.height);

  // Value range over the data and the reference lines.
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  auto take = [&](double v) {
    if (!std::isfinite(v) || (c.log_y && v <= 0)) return;
    lo = std::min(lo, v), hi = std::max(hi, v);
  };
  for (const Series& s : c.series)
    for (double v : s.y) take(v);
  for (const RefLine& r : c.lines) take(r.y);
  bool any_data = false;
  for (const Series& s : c.series)
    for (double v : s.y) any_data = any_data || (std::isfinite(v) && !(c.log_y && v <= 0));
  if (!(hi >= lo)) lo = c.log_y ? 1 : 0, hi = c.log_y ? 10 : 1;

  std::vector<double> ticks;
  double ylo, yhi;
  if (c.log_y) {
    const int d0 = int(std::floor(std::log10(lo))), d1 = std::max(d0 + 1, int(std::ceil(std::log10(hi))));
    for (int d = d0; d <= d1; ++d) ticks.push_back(std::pow(10.0, d));
    ylo = d0, yhi = d1;
  } else {
    ticks = nice_ticks(std::min(0.0, lo), hi * 1.05);
    ylo = ticks.front(), yhi = ticks.back();
  }
  auto ymap = [&](double v) { return c.log_y ? std::log10(v) : v; };

  // Layout: title on top, y tick labels at the left, the legend at the right.
  int tick_w = 0;
  for (double t : ticks) tick_w = std::max(tick_w, text_width(tick_label(t)));
  int legend_w = 0;
  std::vector<std::string> legend;
  for (const Series& s : c.series) legend.push_back(s.label);
  for (const RefLine& r : c.lines) legend.push_back(r.label);
  for (const std::string& l : legend) legend_w = std::max(legend_w, text_width(l) + 30);
  legend_w = std::min(legend_w, c.width / 2);
  const int left = 24 + tick_w + 12, top = 40, bottom = c.height - 58;
  const int right = c.width - 20 - (legend.empty() ? 0 : legend_w + 16);
  if (right - left < 60) throw Error("plot '" + c.title + "': legend too wide for the picture");
  auto py = [&](double v) { return int(std::lround(bottom - (ymap(v) - ylo) / (yhi - ylo) * (bottom - top))); };
  const int n = int(c.categories.size());
  auto px = [&](int i) { return int(std::lround(left + (i + 0.5) * (right - left) / double(n))); };

  cv.text((c.width - text_width(c.title, 2)) / 2, 12, c.title, BLACK, 2);
  // Grid, ticks, numbers.
  for (double t : ticks) {
    const int y = py(t);
    cv.line(left + 1, y, right, y, GRID);
    cv.line(left - 5, y, left, y, AXIS);
    const std::string s = tick_label(t);
    cv.text(left - 8 - text_width(s), y - 3, s, BLACK);
  }
  if (c.log_y)  // minor ticks at 2..9 x 10^k
    for (std::size_t k = 0; k + 1 < ticks.size(); ++k)
      for (int m = 2; m <= 9; ++m) cv.line(left - 3, py(ticks[k] * m), left, py(ticks[k] * m), AXIS);
  for (int i = 0; i < n; ++i) {
    const int x = px(i);
    cv.line(x, bottom, x, bottom + 5, AXIS);
    std::string s = c.categories[std::size_t(i)];
    const int room = (right - left) / n - 4;
    while (s.size() > 1 && text_width(s) > room) s.pop_back();
    cv.text(x - text_width(s) / 2, bottom + 9, s, BLACK);
  }
  cv.frame(left, top, right, bottom, AXIS);
  cv.text((left + right - text_width(c.x_label)) / 2, bottom + 28, c.x_label, BLACK);
  cv.text_up(8, (top + bottom - text_width(c.y_label)) / 2, c.y_label, BLACK);

  // Reference lines (dashed), then the series on top.
  for (const RefLine& r : c.lines) {
    if (!std::isfinite(r.y) || (c.log_y && r.y <= 0)) continue;
    cv.line(left + 1, py(r.y), right - 1, py(r.y), r.colour, 2, 8);
  }
  for (const Series& s : c.series) {
    int last_x = -1, last_y = -1;
    for (int i = 0; i < n && i < int(s.y.size()); ++i) {
      const double v = s.y[std::size_t(i)];
      if (!std::isfinite(v) || (c.log_y && v <= 0)) {
        last_x = -1;  // a gap: the line does not bridge a missing run
        continue;
      }
      const int x = px(i), y = py(v);
      if (last_x >= 0) cv.line(last_x, last_y, x, y, s.colour, 2);
      last_x = x, last_y = y;
    }
    for (int i = 0; i < n && i < int(s.y.size()); ++i) {
      const double v = s.y[std::size_t(i)];
      if (std::isfinite(v) && !(c.log_y && v <= 0)) cv.marker(px(i), py(v), s.marker, s.colour);
    }
  }

  if (!any_data) {
    const std::string note = "no data";
    cv.text((left + right - text_width(note, 2)) / 2, (top + bottom) / 2 - 7, note, AXIS, 2);
  }

  // Legend.
  if (!legend.empty()) {
    const int lx = right + 16;
    int ly = top;
    const int rows = int(legend.size());
    cv.frame(lx - 6, ly - 6, std::min(c.width - 4, lx + legend_w + 2), ly + rows * 16 + 2, AXIS);
    for (const Series& s : c.series) {
      cv.line(lx, ly + 4, lx + 20, ly + 4, s.colour, 2);
      cv.marker(lx + 10, ly + 4, s.marker, s.colour);
      std::string l = s.label;
      while (l.size() > 1 && text_width(l) > legend_w - 30) l.pop_back();
      cv.text(lx + 28, ly + 1, l, BLACK);
      ly += 16;
    }
    for (const RefLine& r : c.lines) {
      cv.line(lx, ly + 4, lx + 20, ly + 4, r.colour, 2, 4);
      std::string l = r.label;
      while (l.size() > 1 && text_width(l) > legend_w - 30) l.pop_back();
      cv.text(lx + 28, ly + 1, l, BLACK);
      ly += 16;
    }
  }
  return cv.img;
}

void write(const Chart& c, const std::string& path) { write_png(render(c), path); }

}  // namespace ptp::plot
