#include "tb/plot.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "models/util/atomic_file.hpp"
#include "models/util/error.hpp"

namespace ptp::plot {

namespace fs = std::filesystem;

namespace {
// A gnuplot string literal: single quotes, a quote doubled; labels are shown as written
// (noenhanced: no sub- or superscripts out of '_' and '^').
std::string quote(const std::string& s) {
  std::string o = "'";
  for (char ch : s) {
    if (ch == '\'') o += "''";
    else if (ch == '\n') o += ' ';
    else o += ch;
  }
  return o + "'";
}
std::string hex(const Rgb& c) {
  char b[16];
  std::snprintf(b, sizeof b, "#%02x%02x%02x", c[0], c[1], c[2]);
  return b;
}
std::string shell_quote(const std::string& s) {
  std::string o = "'";
  for (char ch : s) o += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return o + "'";
}
bool usable(double v, bool log_y) { return std::isfinite(v) && (!log_y || v > 0); }
}  // namespace

Rgb palette(std::size_t i) {
  static const Rgb P[] = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44},  {148, 103, 189}, {140, 86, 75},
                          {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}, {0, 0, 0}};
  return P[i % (sizeof P / sizeof P[0])];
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

std::string script(const Chart& c, const std::string& png_path, const std::string& svg_path) {
  if (c.categories.empty()) throw Error("plot '" + c.title + "': no categories on the x axis");
  if (c.width < 200 || c.height < 150 || c.width > 20000 || c.height > 20000)
    throw Error("plot '" + c.title + "': size " + std::to_string(c.width) + "x" + std::to_string(c.height) +
                " outside 200x150 .. 20000x20000");
  std::ostringstream g;
  g.precision(17);
  const std::size_t n = c.categories.size();
  // gnuplot's point types for circle, square, triangle, diamond (filled), cross, plus
  static const int PT[6] = {7, 5, 9, 13, 2, 1};
  g << "# " << c.title << "\n# drawn by ptp (tb/plot.cpp); gnuplot this file to redraw " << png_path << " and "
    << svg_path << "\n";
  // the data, one block per series: category index and value ('NaN': no point), written here or
  // read from the data file (its rows of the series, through a table)
  bool any = false;
  if (!c.data_setup.empty()) g << c.data_setup << "\n";
  for (std::size_t s = 0; s < c.series.size(); ++s) {
    if (!c.series[s].source.empty()) {
      for (double v : c.series[s].y) any = any || usable(v, c.log_y);
      g << "set datafile separator comma\nset table $S" << s << "\nplot " << quote(c.data_file) << " skip 1 using "
        << c.series[s].source << " with table if (" << (c.series[s].where.empty() ? "1" : c.series[s].where) << ")\n"
        << "unset table\nset datafile separator whitespace\n";
      continue;
    }
    g << "$S" << s << " << EOD\n";
    for (std::size_t i = 0; i < n; ++i) {
      const double v = i < c.series[s].y.size() ? c.series[s].y[i] : NAN;
      g << i << " ";
      if (usable(v, c.log_y)) {
        g << v << "\n";
        any = true;
      } else {
        g << "NaN\n";
      }
    }
    g << "EOD\n";
  }
  g << "set encoding utf8\nset termoption noenhanced\n";
  g << "set title " << quote(c.title) << "\n";
  g << "set xlabel " << quote(c.x_label) << "\nset ylabel " << quote(c.y_label) << "\n";
  g << "set xrange [-0.5:" << double(n) - 0.5 << "]\nset xtics (";
  for (std::size_t i = 0; i < n; ++i) g << (i ? ", " : "") << quote(c.categories[i]) << " " << i;
  g << ")";
  if (n > 6) g << " rotate by -30";
  g << "\nset grid ytics lc rgb '#e1e1e1'\nset key outside right top box opaque\n";
  if (c.log_y) g << "set logscale y\nset format y '%g'\n";

  if (!any && c.lines.empty()) g << "set yrange [" << (c.log_y ? "1:10" : "0:1") << "]\n";
  if (!any) g << "set label 1 'no data' at graph 0.5, graph 0.5 center\n";
  std::vector<std::string> items;
  for (std::size_t s = 0; s < c.series.size(); ++s) {
    const Series& x = c.series[s];
    bool has = false;
    for (double v : x.y) has = has || usable(v, c.log_y);
    if (!has) {  // (gnuplot refuses a plot whose points are all undefined: a legend entry only)
      items.push_back("NaN with linespoints lw 2 pt " + std::to_string(PT[((x.marker % 6) + 6) % 6]) + " lc rgb '" + hex(x.colour) +
                      "' title " + quote(x.label + " (no data)"));
      continue;
    }
    items.push_back("$S" + std::to_string(s) + " using 1:2 with linespoints lw 2 ps 1.3 pt " +
                    std::to_string(PT[((x.marker % 6) + 6) % 6]) + " lc rgb '" + hex(x.colour) + "' title " + quote(x.label));
  }
  for (const RefLine& l : c.lines) {
    if (!usable(l.y, c.log_y)) continue;
    std::ostringstream v;
    v.precision(17);
    v << l.y;
    items.push_back(v.str() + " with lines dt 2 lw 2 lc rgb '" + hex(l.colour) + "' title " + quote(l.label));
  }
  bool drawable = any;
  for (const RefLine& l : c.lines) drawable = drawable || usable(l.y, c.log_y);
  if (!drawable) items.push_back(std::string(c.log_y ? "1" : "0") + " with lines lc rgb '#ffffff' notitle");
  std::string plot = "plot ";
  for (std::size_t i = 0; i < items.size(); ++i) plot += (i ? ", \\\n     " : "") + items[i];
  g << "set terminal pngcairo size " << c.width << "," << c.height << " font 'sans,10'\n";
  g << "set output " << quote(png_path) << "\n" << plot << "\nunset output\n";
  g << "set terminal svg size " << c.width << "," << c.height << " font 'sans,10' background '#ffffff'\n";
  g << "set output " << quote(svg_path) << "\nreplot\nunset output\n";
  return g.str();
}

std::string gnuplot_command() {
  const char* e = std::getenv("PTP_GNUPLOT");
  return e && *e ? e : "gnuplot";
}

void require_gnuplot() {
  static int ok = -1;
  if (ok < 0) ok = std::system((shell_quote(gnuplot_command()) + " -e 'exit' >/dev/null 2>&1").c_str()) == 0;
  if (!ok)
    throw Error("the plots need gnuplot ('" + gnuplot_command() +
                "' does not run): apt-get install gnuplot-nox, or bash scripts/install-deps.sh");
}

void write(const Chart& c, const std::string& png_path) {
  require_gnuplot();
  const fs::path png(png_path);
  const fs::path svg = fs::path(png).replace_extension(".svg"), gp = fs::path(png).replace_extension(".gp");
  // gnuplot writes temporary names, renamed when it succeeded: each picture whole or not at all
  const std::string png_tmp = png.string() + ".tmp", svg_tmp = svg.string() + ".tmp";
  const std::string text = script(c, png_tmp, svg_tmp);
  const std::string gp_tmp = gp.string() + ".run";
  {
    std::ofstream o(gp_tmp);
    o << text;
    if (!o) throw Error("cannot write " + gp_tmp);
  }
  const std::string err = gp.string() + ".err";
  const int rc = std::system((shell_quote(gnuplot_command()) + " " + shell_quote(gp_tmp) + " 2>" + shell_quote(err)).c_str());
  std::string msg;
  {
    std::ifstream e(err);
    std::getline(e, msg, '\0');
  }
  std::error_code ec;
  fs::remove(err, ec);
  fs::remove(gp_tmp, ec);
  if (rc != 0 || !fs::exists(png_tmp) || !fs::exists(svg_tmp)) {
    fs::remove(png_tmp, ec);
    fs::remove(svg_tmp, ec);
    throw Error("gnuplot failed on '" + c.title + "'" + (msg.empty() ? std::string() : ": " + msg));
  }
  fs::rename(png_tmp, png);
  fs::rename(svg_tmp, svg);
  // the program as a user redraws it: the final names
  write_file_atomic(gp.string(), [&](std::ostream& o) { o << script(c, png.string(), svg.string()); });
}

}  // namespace ptp::plot
