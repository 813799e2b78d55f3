#include "models/exact/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/geometric.hpp>

#include "models/util/error.hpp"

namespace ptp::exact {

namespace {
constexpr double RAD2DEG = 180.0 / M_PI;

double angle_deg(const glm::dvec3& a, const glm::dvec3& b) {
  return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b)) * RAD2DEG;
}

// One row/column of the squared distance transform (Felzenszwalb & Huttenlocher 2012).
void dt1d(const double* f, int n, double* d, int* v, double* z) {
  const double inf = std::numeric_limits<double>::infinity();
  int k = 0;
  int first = -1;
  for (int q = 0; q < n; ++q)
    if (f[q] < inf) { first = q; break; }
  if (first < 0) {
    for (int q = 0; q < n; ++q) d[q] = inf;
    return;
  }
  v[0] = first;
  z[0] = -inf;
  z[1] = inf;
  for (int q = first + 1; q < n; ++q) {
    if (!(f[q] < inf)) continue;
    double s;
    for (;;) {
      const int p = v[k];
      s = ((f[q] + double(q) * q) - (f[p] + double(p) * p)) / (2.0 * (q - p));
      if (s <= z[k]) { --k; continue; }  // never at k = 0: z[0] = -inf
      break;
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = inf;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < q) ++k;
    const double dq = double(q - v[k]);
    d[q] = dq * dq + f[v[k]];
  }
}

Stat silhouette(const std::vector<uint8_t>& from, const std::vector<double>& dist_sq_to, double S) {
  std::vector<double> v;
  for (std::size_t i = 0; i < from.size(); ++i)
    if (from[i]) v.push_back(std::sqrt(dist_sq_to[i]) / S);
  return stat_of(v);
}
}  // namespace

Stat stat_of(std::vector<double>& v) {
  Stat s;
  s.n = v.size();
  if (v.empty()) return s;
  double sum = 0;
  for (double x : v) {
    sum += x;
    s.max = std::max(s.max, x);
  }
  s.mean = sum / double(v.size());
  // nearest rank: the smallest value with at least 99 % of the values at or below it
  const std::size_t rank = std::size_t(std::ceil(0.99 * double(v.size())));
  const std::size_t idx = rank == 0 ? 0 : rank - 1;
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(idx), v.end());
  s.p99 = v[idx];
  return s;
}

std::vector<double> distance_transform_sq(const std::vector<uint8_t>& mask, int w, int h) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> out(std::size_t(w) * h);
  const std::size_t n = std::size_t(std::max(w, h));
  std::vector<double> f(n), d(n), z(n + 1);
  std::vector<int> v(n);
  // columns first
  for (int x = 0; x < w; ++x) {
    for (int y = 0; y < h; ++y) f[std::size_t(y)] = mask[std::size_t(y) * w + x] ? 0.0 : inf;
    dt1d(f.data(), h, d.data(), v.data(), z.data());
    for (int y = 0; y < h; ++y) out[std::size_t(y) * w + x] = d[std::size_t(y)];
  }
  for (int y = 0; y < h; ++y) {
    double* row = &out[std::size_t(y) * w];
    for (int x = 0; x < w; ++x) f[std::size_t(x)] = row[x];
    dt1d(f.data(), w, d.data(), v.data(), z.data());
    for (int x = 0; x < w; ++x) row[x] = d[std::size_t(x)];
  }
  return out;
}

std::vector<uint8_t> coverage_edges(const std::vector<uint8_t>& hit, int w, int h) {
  std::vector<uint8_t> e(hit.size(), 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t i = std::size_t(y) * w + x;
      if (!hit[i]) continue;
      const bool edge = (x > 0 && !hit[i - 1]) || (x + 1 < w && !hit[i + 1]) ||
                        (y > 0 && !hit[i - std::size_t(w)]) || (y + 1 < h && !hit[i + std::size_t(w)]);
      e[i] = edge;
    }
  return e;
}

Metrics compare(const SampleBuffer& a, const SampleBuffer& b, double l_max) {
  if (a.width != b.width || a.height != b.height || a.S != b.S || a.s.size() != b.s.size())
    throw Error("compare: the two frames differ in size (" + std::to_string(a.width) + "x" +
                std::to_string(a.height) + " S " + std::to_string(a.S) + " against " + std::to_string(b.width) +
                "x" + std::to_string(b.height) + " S " + std::to_string(b.S) + ")");
  Metrics m;
  m.samples = a.s.size();
  m.l_max = l_max;
  std::vector<double> depth, nrm, nrm2;
  double signed_sum = 0;
  const int w = a.ws(), h = a.hs();
  std::vector<uint8_t> ha(m.samples), hb(m.samples);
  for (std::size_t i = 0; i < m.samples; ++i) {
    const Sample &x = a.s[i], &y = b.s[i];
    ha[i] = x.hit;
    hb[i] = y.hit;
    m.hit_a += x.hit;
    m.hit_b += y.hit;
    if (x.hit && !y.hit) ++m.only_a;
    if (!x.hit && y.hit) ++m.only_b;
    if (!(x.hit && y.hit)) continue;
    ++m.both;
    if (l_max > 0 && std::fabs(x.dist - y.dist) > l_max) ++m.depth_beyond_lmax;
    const double rel = y.dist > 0 ? (x.dist - y.dist) / y.dist : 0.0;
    depth.push_back(std::fabs(rel));
    signed_sum += rel;
    const double th = angle_deg(a.normal(x), b.normal(y));
    nrm.push_back(th);
    nrm2.push_back(std::min(th, 180.0 - th));
  }
  m.depth_rel_signed_mean = m.both ? signed_sum / double(m.both) : 0.0;
  m.depth_rel = stat_of(depth);
  m.normal_deg = stat_of(nrm);
  m.normal_two_sided_deg = stat_of(nrm2);
  for (int yy = 0; yy < h; ++yy)
    for (int xx = 0; xx < w; ++xx) {
      const std::size_t i = std::size_t(yy) * std::size_t(w) + std::size_t(xx);
      if (!hb[i] || ha[i]) continue;
      bool inside = true;
      for (int dy = -1; dy <= 1 && inside; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int u = xx + dx, v = yy + dy;
          if (u < 0 || v < 0 || u >= w || v >= h) continue;
          if (!hb[std::size_t(v) * std::size_t(w) + std::size_t(u)]) { inside = false; break; }
        }
      m.holes_inside += inside;
    }
  const std::vector<uint8_t> ea = coverage_edges(ha, w, h), eb = coverage_edges(hb, w, h);
  for (uint8_t e : ea) m.edge_a += e;
  for (uint8_t e : eb) m.edge_b += e;
  if (m.edge_a && m.edge_b) {
    m.silhouette_a_to_b = silhouette(ea, distance_transform_sq(eb, w, h), double(a.S));
    m.silhouette_b_to_a = silhouette(eb, distance_transform_sq(ea, w, h), double(a.S));
  }
  return m;
}

namespace {
nlohmann::json stat_json(const Stat& s) { return {{"n", s.n}, {"mean", s.mean}, {"p99", s.p99}, {"max", s.max}}; }
}  // namespace

nlohmann::json to_json(const Metrics& m) {
  return {{"samples", m.samples},
          {"coverage",
           {{"hit_a", m.hit_a},
            {"hit_b", m.hit_b},
            {"both", m.both},
            {"only_a", m.only_a},
            {"only_b", m.only_b},
            {"mismatch_fraction", m.mismatch_fraction()},
            {"only_a_fraction_of_b", m.hit_b ? double(m.only_a) / double(m.hit_b) : 0.0},
            {"only_b_fraction_of_b", m.hit_b ? double(m.only_b) / double(m.hit_b) : 0.0},
            {"holes_inside", m.holes_inside}}},
          {"depth_rel", stat_json(m.depth_rel)},
          {"depth_beyond_lmax", {{"l_max", m.l_max}, {"count", m.depth_beyond_lmax},
                                 {"fraction_of_both", m.depth_beyond_lmax_fraction()}}},
          {"depth_rel_signed_mean", m.depth_rel_signed_mean},
          {"normal_deg", stat_json(m.normal_deg)},
          {"normal_two_sided_deg", stat_json(m.normal_two_sided_deg)},
          {"silhouette_px",
           {{"edge_samples_a", m.edge_a},
            {"edge_samples_b", m.edge_b},
            {"a_to_b", stat_json(m.silhouette_a_to_b)},
            {"b_to_a", stat_json(m.silhouette_b_to_a)}}}};
}

DiffFields diff_fields(const SampleBuffer& a, const SampleBuffer& b) {
  if (a.width != b.width || a.height != b.height || a.S != b.S || a.s.size() != b.s.size())
    throw Error("compare: the two frames differ in size");
  DiffFields d;
  d.ws = a.ws();
  d.hs = a.hs();
  d.S = a.S;
  const std::size_t n = a.s.size();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  d.coverage.assign(n, 0);
  d.depth_rel.assign(n, nan);
  d.normal_deg.assign(n, nan);
  for (std::size_t i = 0; i < n; ++i) {
    const Sample &x = a.s[i], &y = b.s[i];
    d.coverage[i] = x.hit && y.hit ? 1 : x.hit ? 2 : y.hit ? 3 : 0;
    if (x.hit && y.hit) {
      d.depth_rel[i] = float(y.dist > 0 ? std::fabs(x.dist - y.dist) / y.dist : 0.0);
      d.normal_deg[i] = float(angle_deg(a.normal(x), b.normal(y)));
    }
  }
  return d;
}

}  // namespace ptp::exact
