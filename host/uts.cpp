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

}  // namespace ptp::host
