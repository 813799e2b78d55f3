#include "host/uts.hpp"

#include <cmath>
#include <sstream>

#include <glm/geometric.hpp>

#include "models/util/error.hpp"

namespace ptp::host {

double pixel_gamma(const CameraSpec& cam) {
  const double p = 2.0 * std::tan(0.5 * cam.fov_deg * M_PI / 180.0) / double(cam.width);
  return 2.0 * std::atan(0.5 * p);
}

double dmin_eq15(double size, const CameraSpec& cam) {
  const double theta = std::min(cam.fov_deg, vertical_fov_deg(cam.fov_deg, cam.width, cam.height));
  return size / (2.0 * std::tan(0.5 * theta * M_PI / 180.0));
}

UtsParams make_uts_params(double d_min, double gamma, int m, double size, double area) {
  if (!(d_min > 0.0) || !std::isfinite(d_min)) throw Error("D_min must be positive and finite");
  if (!(gamma > 0.0 && gamma < M_PI)) throw Error("gamma must lie in (0, pi) radians");
  if (m < 2 || m > (1 << 12)) throw Error("M must lie in 2..4096 (got " + std::to_string(m) + ")");
  UtsParams u;
  u.d_min = d_min;
  u.gamma = gamma;
  u.m = m;
  u.size = size;
  u.l_max = 2.0 * d_min * std::tan(0.5 * gamma);
  u.delta_l = u.l_max / m;
  u.n_vertex = size > 0 ? std::log2(size / u.delta_l) : 0.0;
  u.n_offset = std::log2(double(m));
  u.n_t_estimate = area / (std::sqrt(3.0) / 4.0 * u.l_max * u.l_max);
  return u;
}

glm::dvec3 grid_to_world(const ObjectTransform& xf, const int32_t* v) {
  return xf.origin + xf.delta_l * (xf.rot * glm::dvec3(v[0], v[1], v[2]));
}

GridStream quantize(const Mesh& mesh, const Strips& strips, double delta_l) {
  GridStream gs;
  const Bounds b = bounds(mesh);
  gs.xf.origin = b.centre();
  gs.xf.delta_l = delta_l;
  std::vector<int32_t> grid(3 * mesh.positions.size());
  double max_err = 0.0, sum_sq = 0.0, radius = 0.0;
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const glm::dvec3 q = (mesh.positions[i] - gs.xf.origin) / delta_l;
    for (int c = 0; c < 3; ++c) {
      const double r = std::nearbyint(q[c]);
      if (!(std::fabs(r) <= dp::VERTEX_MAX)) {
        std::ostringstream m;
        m << "the object does not fit the " << dp::VERTEX_BITS << "-bit vertex format at grid step "
          << delta_l << " (needs " << std::ceil(std::log2(std::fabs(q[c]) + 1)) + 1
          << " bits); raise D_min or lower M";
        throw Error(m.str());
      }
      grid[3 * i + c] = int32_t(r);
    }
    const glm::dvec3 w = grid_to_world(gs.xf, &grid[3 * i]);
    const double e = glm::length(w - mesh.positions[i]);
    max_err = std::max(max_err, e);
    sum_sq += e * e;
    radius = std::max(radius, glm::length(w - gs.xf.origin));
  }
  gs.quant_max_error = max_err;
  gs.quant_rms_error = mesh.positions.empty() ? 0.0 : std::sqrt(sum_sq / mesh.positions.size());
  gs.radius = radius;
  gs.xyz.reserve(3 * strips.indices.size());
  gs.begin.reserve(strips.count() + 1);
  for (std::size_t s = 0; s < strips.count(); ++s) {
    gs.begin.push_back(uint32_t(gs.xyz.size() / 3));
    const std::size_t n = strips.begin[s + 1] - strips.begin[s];
    for (std::size_t k = strips.begin[s]; k < strips.begin[s + 1]; ++k) {
      const uint32_t v = strips.indices[k];
      gs.xyz.insert(gs.xyz.end(), &grid[3 * v], &grid[3 * v] + 3);
    }
    if (n >= 3) gs.triangles += n - 2;
  }
  gs.begin.push_back(uint32_t(gs.xyz.size() / 3));
  if (gs.xyz.size() / 3 > 0xFFFFFFF0u) throw Error("stream too long for 32-bit strip offsets");
  return gs;
}

}  // namespace ptp::host
