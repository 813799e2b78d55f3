// The error metrics of models/exact/metrics.hpp on synthetic frames with known answers
// (docs/accuracy.md): a shifted copy, a flipped normal, a one-pixel dilation, and the pieces
// (percentiles, the distance transform, frame-buffer conversion) against brute force.
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

#include <glm/geometric.hpp>

#include "hw/datapath/datapath.hpp"
#include "models/exact/exact.hpp"
#include "models/exact/metrics.hpp"
#include "models/util/error.hpp"
#include "tb/image.hpp"

#ifndef PTP_BIN
#define PTP_BIN "ptp"
#endif

using namespace ptp;
using exact::Sample;
using exact::SampleBuffer;

namespace {
// A frame of W x H pixels, S per axis; samples inside the axis-aligned sample rectangle
// [x0, x1) x [y0, y1) hit a tilted plane: dist = 2 + 0.001 col, normal (0, 0, 1).
SampleBuffer rect(int W, int H, int S, int x0, int y0, int x1, int y1) {
  SampleBuffer b;
  b.width = W;
  b.height = H;
  b.S = S;
  b.s.assign(std::size_t(W * S) * (H * S), Sample{});
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      Sample& s = b.s[std::size_t(y) * b.ws() + x];
      s.hit = true;
      s.dist = 2.0 + 0.001 * x;
      s.ng = s.ns = glm::dvec3(0, 0, 1);
    }
  return b;
}
}  // namespace

TEST_CASE("metrics: identical frames have no error", "[metrics]") {
  const SampleBuffer a = rect(64, 48, 1, 10, 8, 50, 40);
  const exact::Metrics m = exact::compare(a, a);
  CHECK(m.only_a == 0);
  CHECK(m.only_b == 0);
  CHECK(m.both == 40u * 32u);
  CHECK(m.depth_rel.max == 0.0);
  CHECK(m.normal_deg.max == Approx(0.0).margin(1e-12));
  CHECK(m.silhouette_a_to_b.max == 0.0);
  CHECK(m.silhouette_b_to_a.max == 0.0);
  CHECK(m.edge_a == 2u * 40u + 2u * 30u);  // the ring of a 40 x 32 rectangle
}

TEST_CASE("metrics: a copy shifted in depth has a known relative depth error", "[metrics]") {
  const SampleBuffer b = rect(64, 48, 2, 20, 16, 100, 80);
  SampleBuffer a = b;
  for (Sample& s : a.s)
    if (s.hit) s.dist *= 1.0 + 3e-3;  // every hit 0.3 % farther
  const exact::Metrics m = exact::compare(a, b);
  CHECK(m.depth_rel.n == 80u * 64u);
  CHECK(m.depth_rel.mean == Approx(3e-3).epsilon(1e-9));
  CHECK(m.depth_rel.max == Approx(3e-3).epsilon(1e-9));
  CHECK(m.depth_rel_signed_mean == Approx(3e-3).epsilon(1e-9));
  CHECK(m.only_a + m.only_b == 0);

  // A constant offset on the plane dist = 2 + 0.001 col: rel = 0.01 / dist, known per sample.
  SampleBuffer c = b;
  double expect_max = 0, expect_sum = 0;
  int n = 0;
  for (int row = 0; row < c.hs(); ++row)
    for (int col = 0; col < c.ws(); ++col) {
      Sample& s = c.s[std::size_t(row) * c.ws() + col];
      if (!s.hit) continue;
      const double rel = 0.01 / s.dist;
      expect_max = std::max(expect_max, rel);
      expect_sum += rel;
      ++n;
      s.dist -= 0.01;  // nearer
    }
  const exact::Metrics mc = exact::compare(c, b);
  CHECK(mc.depth_rel.max == Approx(expect_max).epsilon(1e-9));
  CHECK(mc.depth_rel.mean == Approx(expect_sum / n).epsilon(1e-9));
  CHECK(mc.depth_rel_signed_mean == Approx(-expect_sum / n).epsilon(1e-9));
}

TEST_CASE("metrics: a flipped normal is 180 degrees (0 two-sided)", "[metrics]") {
  const SampleBuffer b = rect(32, 32, 1, 4, 4, 28, 28);
  SampleBuffer a = b;
  for (Sample& s : a.s) s.ng = s.ns = -s.ng;
  const exact::Metrics m = exact::compare(a, b);
  CHECK(m.normal_deg.mean == Approx(180.0));
  CHECK(m.normal_deg.max == Approx(180.0));
  CHECK(m.normal_two_sided_deg.max == Approx(0.0).margin(1e-9));
  // A normal tilted by a known angle about x.
  const double th = 7.5 * M_PI / 180.0;
  for (Sample& s : a.s) s.ng = s.ns = glm::dvec3(0, std::sin(th), std::cos(th));
  const exact::Metrics m2 = exact::compare(a, b);
  CHECK(m2.normal_deg.mean == Approx(7.5));
  CHECK(m2.normal_deg.p99 == Approx(7.5));
  // The displayed normal: a smooth buffer is compared by ns, a flat one by ng.
  SampleBuffer c = b;
  c.smooth = true;
  for (Sample& s : c.s) s.ng = -s.ns;
  CHECK(exact::compare(c, b).normal_deg.max == Approx(0.0).margin(1e-9));
}

TEST_CASE("metrics: a one-pixel dilation gives its coverage and a 1 px silhouette displacement", "[metrics]") {
  const int w = 30, h = 20, x0 = 17, y0 = 11;
  const SampleBuffer b = rect(64, 48, 1, x0, y0, x0 + w, y0 + h);
  // 4-neighbour dilation: the rectangle grown by one pixel on each side, corners not filled
  SampleBuffer a = b;
  for (int y = 0; y < b.hs(); ++y)
    for (int x = 0; x < b.ws(); ++x) {
      if (b.at(x, y).hit) continue;
      const bool nb = (x > 0 && b.at(x - 1, y).hit) || (x + 1 < b.ws() && b.at(x + 1, y).hit) ||
                      (y > 0 && b.at(x, y - 1).hit) || (y + 1 < b.hs() && b.at(x, y + 1).hit);
      if (nb) {
        Sample& s = a.s[std::size_t(y) * a.ws() + x];
        s.hit = true;
        s.dist = 2.0;
        s.ng = s.ns = glm::dvec3(0, 0, 1);
      }
    }
  const exact::Metrics m = exact::compare(a, b);
  CHECK(m.only_a == std::size_t(2 * w + 2 * h));
  CHECK(m.only_b == 0);
  CHECK(m.silhouette_a_to_b.mean == Approx(1.0));
  CHECK(m.silhouette_a_to_b.max == Approx(1.0));
  CHECK(m.silhouette_b_to_a.mean == Approx(1.0));
  CHECK(m.silhouette_b_to_a.max == Approx(1.0));
  const exact::Metrics r = exact::compare(b, a);  // the other way round: only_b
  CHECK(r.only_b == std::size_t(2 * w + 2 * h));
  CHECK(r.only_a == 0);

  // 8-neighbour dilation (corners filled): A's corners are sqrt(2) px from B's nearest edge.
  const SampleBuffer a8 = rect(64, 48, 1, x0 - 1, y0 - 1, x0 + w + 1, y0 + h + 1);
  const exact::Metrics m8 = exact::compare(a8, b);
  CHECK(m8.only_a == std::size_t((w + 2) * (h + 2) - w * h));
  CHECK(m8.silhouette_a_to_b.max == Approx(std::sqrt(2.0)));
  CHECK(m8.silhouette_b_to_a.max == Approx(1.0));

  // With 4 x 4 supersampling a dilation by one pixel is four samples: still 1 px.
  const int S = 4;
  const SampleBuffer bs = rect(64, 48, S, S * x0, S * y0, S * (x0 + w), S * (y0 + h));
  const SampleBuffer as = rect(64, 48, S, S * (x0 - 1), S * y0, S * (x0 + w + 1), S * (y0 + h));  // wider only
  const exact::Metrics ms = exact::compare(as, bs);
  CHECK(ms.only_a == std::size_t(2 * S * S * h));
  CHECK(ms.silhouette_a_to_b.max == Approx(1.0));  // the left and right sides moved by 1 px
}

TEST_CASE("metrics: frames of different sizes are refused", "[metrics]") {
  const SampleBuffer a = rect(32, 24, 1, 0, 0, 4, 4), b = rect(32, 24, 2, 0, 0, 4, 4);
  CHECK_THROWS_AS(exact::compare(a, b), Error);
}

TEST_CASE("metrics: the 99th percentile is a nearest rank", "[metrics]") {
  std::vector<double> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);
  const exact::Stat s = exact::stat_of(v);
  CHECK(s.n == 100);
  CHECK(s.mean == Approx(50.5));
  CHECK(s.p99 == 99.0);
  CHECK(s.max == 100.0);
  std::vector<double> one{3.0};
  CHECK(exact::stat_of(one).p99 == 3.0);
  std::vector<double> none;
  CHECK(exact::stat_of(none).n == 0);
}

TEST_CASE("metrics: the distance transform equals brute force", "[metrics]") {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const int w = 5 + int(rng() % 40), h = 5 + int(rng() % 30);
    std::vector<uint8_t> mask(std::size_t(w) * h, 0);
    const int set = trial == 0 ? 0 : 1 + int(rng() % 12);
    for (int k = 0; k < set; ++k) mask[rng() % mask.size()] = 1;
    const std::vector<double> d = exact::distance_transform_sq(mask, w, h);
    int bad = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        double best = std::numeric_limits<double>::infinity();
        for (int v = 0; v < h; ++v)
          for (int u = 0; u < w; ++u)
            if (mask[std::size_t(v) * w + u]) best = std::min(best, double((u - x) * (u - x) + (v - y) * (v - y)));
        bad += d[std::size_t(y) * w + x] != best;
      }
    CHECK(bad == 0);
  }
}

TEST_CASE("metrics: the frame buffer converts to samples and back", "[metrics]") {
  FrameBuffer fb;
  fb.reset(16, 12, 2);
  fb.t_shift = 3;
  fb.delta_l = 0.125;
  std::mt19937 rng(3);
  for (std::size_t i = 0; i < fb.key.size(); i += 3) {
    const uint32_t t = 1000000u + uint32_t(rng() % 100000000u);
    dp::Cross c{{int64_t(rng() % 2001) - 1000, int64_t(rng() % 2001) - 1000, int64_t(rng() % 2001) - 1000}};
    if (c.zero()) c.n[0] = 5;
    fb.key[i] = dp::fb_key(t, dp::normal_code(c));
  }
  const SampleBuffer sb = exact::from_fb(fb, nullptr);
  // dist is sqrt(t 2^shift) grid units, times Δl
  const uint32_t t0 = dp::fb_key_t(fb.key[0]);
  CHECK(sb.s[0].dist == Approx(std::sqrt(double(t0) * 8.0) * 0.125).epsilon(1e-12));
  const FrameBuffer back = exact::to_fb(sb, fb);
  int bad_t = 0, bad_n = 0, bad_empty = 0;
  for (std::size_t i = 0; i < fb.key.size(); ++i) {
    if ((fb.key[i] == dp::FB_EMPTY) != (back.key[i] == dp::FB_EMPTY)) { ++bad_empty; continue; }
    if (fb.key[i] == dp::FB_EMPTY) continue;
    const int64_t dt = int64_t(dp::fb_key_t(fb.key[i])) - int64_t(dp::fb_key_t(back.key[i]));
    bad_t += dt < -1 || dt > 1;
    int32_t p[3], q[3];
    dp::unpack_normal(dp::fb_key_normal(fb.key[i]), p);
    dp::unpack_normal(dp::fb_key_normal(back.key[i]), q);
    const glm::dvec3 u(p[0], p[1], p[2]), v(q[0], q[1], q[2]);
    const double ang = std::acos(std::min(1.0, glm::dot(u, v) / (glm::length(u) * glm::length(v)))) * 180 / M_PI;
    bad_n += ang > 0.5;  // one code step of a 10-bit component is < 0.23 degrees
  }
  CHECK(bad_empty == 0);
  CHECK(bad_t == 0);
  CHECK(bad_n == 0);
}

TEST_CASE("ptp compare: the command line gives the render hook's metrics for the same pair", "[metrics][cli]") {
  namespace fs = std::filesystem;
  const fs::path d = fs::temp_directory_path() / ("ptp_test_compare_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  auto sh = [](const std::string& cmd) {
    const int st = std::system(cmd.c_str());
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  };
  const std::string bin = PTP_BIN, f = " --width 96 --height 72 --png '' --quiet";
  const std::string a = (d / "a.fb").string(), b = (d / "b.fb").string(), r = (d / "r.json").string(),
                    m = (d / "m.json").string(), png = (d / "m").string();
  REQUIRE(sh(bin + " render --fb " + a + f) == 0);
  REQUIRE(sh(bin + " render --reference exact-uts --fb " + b + " --json " + r + f) == 0);
  REQUIRE(sh(bin + " compare " + a + " " + b + " --json " + m + " --diff-png " + png + " > /dev/null") == 0);
  nlohmann::json jr, jm;
  std::ifstream(r) >> jr;
  std::ifstream(m) >> jm;
  // the reference written as .fb keeps its coverage exactly: the same coverage metrics
  const nlohmann::json& cr = jr["reference"]["metrics_model_vs_reference"]["coverage"];
  const nlohmann::json& cm = jm["metrics"]["coverage"];
  for (const char* k : {"hit_a", "hit_b", "only_a", "only_b"}) CHECK(cr[k] == cm[k]);
  CHECK(jm["metrics"]["depth_rel"]["mean"].get<double>() ==
        Approx(jr["reference"]["metrics_model_vs_reference"]["depth_rel"]["mean"].get<double>()).epsilon(1e-3));
  CHECK(jr["reference"]["fb_sha256"] != jr["fb_sha256"]);
  const Image im = read_png(png + "_coverage.png");
  CHECK(im.width == 96);
  CHECK(im.height == 72);
  CHECK(fs::exists(png + "_depth.png"));
  CHECK(fs::exists(png + "_normal.png"));
  // a frame compared with itself: no error at all
  REQUIRE(sh(bin + " compare " + a + " " + a + " --json " + m + " > /dev/null") == 0);
  nlohmann::json js;
  std::ifstream(m) >> js;
  CHECK(js["metrics"]["coverage"]["only_a"] == 0);
  CHECK(js["metrics"]["depth_rel"]["max"].get<double>() == 0.0);
  fs::remove_all(d);
}
