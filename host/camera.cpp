#include "host/camera.hpp"

#include <cmath>
#include <sstream>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

#include "models/util/error.hpp"

namespace ptp::host {

namespace {
int64_t to_fixed(double v, int frac_bits, int int_bits, const char* what) {
  const double scaled = std::ldexp(v, frac_bits);
  const double lim = std::ldexp(1.0, int_bits + frac_bits);
  if (!std::isfinite(scaled) || std::fabs(scaled) >= lim) {
    std::ostringstream m;
    m << what << " = " << v << " does not fit its fixed-point format (" << int_bits
      << " integer bits); see docs/formats.md";
    throw Error(m.str());
  }
  return int64_t(std::llround(scaled));
}
}  // namespace

int supersample_per_axis(int n_sub) {
  for (int s = 1; s <= 16; s *= 2)
    if (s * s == n_sub) return s;
  throw Error("--supersample " + std::to_string(n_sub) +
              ": N_sub must be S*S sub-rays per pixel with S a power of two up to 16 "
              "(1, 4, 16, 64, 256)");
}

double vertical_fov_deg(double fov_h_deg, int width, int height) {
  const double th = std::tan(0.5 * fov_h_deg * M_PI / 180.0);
  return 2.0 * std::atan(th * double(height) / double(width)) * 180.0 / M_PI;
}

glm::dvec3 Frame::ray_dir(int col, int row) const {
  const double a = (col + 0.5 - 0.5 * ws) * p_sub;
  const double b = (0.5 * hs - row - 0.5) * p_sub;
  return f_w + a * z_w + b * y_w;
}

Frame make_frame(const CameraSpec& cam, const ObjectTransform& xf, const FrameOptions& opt) {
  if (cam.width <= 0 || cam.height <= 0)
    throw Error("image size must be positive (got " + std::to_string(cam.width) + "x" +
                std::to_string(cam.height) + ")");
  if (cam.width % 2 || cam.height % 2)
    throw Error("image width and height must be even (the paper's rays need an even pixel count; got " +
                std::to_string(cam.width) + "x" + std::to_string(cam.height) + ")");
  if (!(cam.fov_deg > 0.0 && cam.fov_deg < 180.0))
    throw Error("field of view must lie strictly between 0 and 180 degrees (got " +
                std::to_string(cam.fov_deg) + ")");
  if (!(xf.delta_l > 0.0) || !std::isfinite(xf.delta_l)) throw Error("object grid step must be positive");
  Frame fr;
  fr.cam = cam;
  fr.xf = xf;
  fr.S = supersample_per_axis(cam.n_sub);
  fr.ws = cam.width * fr.S;
  fr.hs = cam.height * fr.S;
  if (fr.ws / 2 + 1 >= dp::INDEX_SAT || fr.hs / 2 + 1 >= dp::INDEX_SAT)
    throw Error("width*S or height*S exceeds the ray-index format (" +
                std::to_string(dp::INDEX_BITS) + " bits)");
  fr.p_sub = 2.0 * std::tan(0.5 * cam.fov_deg * M_PI / 180.0) / double(fr.ws);
  fr.fov_v_deg = vertical_fov_deg(cam.fov_deg, cam.width, cam.height);

  const double vl = glm::length(cam.view);
  if (!(vl > 0.0) || !std::isfinite(vl)) throw Error("view direction must be a non-zero vector");
  fr.f_w = cam.view / vl;
  const glm::dvec3 right = glm::cross(fr.f_w, cam.up);
  const double rl = glm::length(right);
  if (!(rl > 1e-9 * glm::length(cam.up))) throw Error("up vector must not be parallel to the view direction");
  fr.z_w = right / rl;
  fr.y_w = glm::cross(fr.z_w, fr.f_w);
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(cam.eye[i])) throw Error("eye position must be finite");

  // World → object: grid = rot^T (world - origin) / delta_l; directions: rot^T d.
  const glm::dmat3 rt = glm::transpose(xf.rot);
  fr.h_o = rt * (cam.eye - xf.origin) / xf.delta_l;
  fr.f_o = rt * fr.f_w;
  fr.z_o = rt * fr.z_w;
  fr.y_o = rt * fr.y_w;

  dp::FrameRegs& g = fr.regs;
  for (int i = 0; i < 3; ++i) {
    g.h[i] = to_fixed(fr.h_o[i], dp::H.frac_bits, dp::H.int_bits, "eye position h (object grid units)");
    g.n_z[i] = to_fixed(fr.z_o[i] / fr.p_sub, dp::PLANE.frac_bits, dp::PLANE.int_bits,
                        "normal of plane beta / p_sub");
    g.n_y[i] = to_fixed(fr.y_o[i] / fr.p_sub, dp::PLANE.frac_bits, dp::PLANE.int_bits,
                        "normal of plane alpha / p_sub");
    g.f[i] = to_fixed(fr.f_o[i], dp::SCREEN.frac_bits, dp::SCREEN.int_bits, "screen normal");
  }
  // l is e scaled: l_raw = e[grid] * 2^D_FRAC. The near limit is at least one LSB of l.
  const double near_grid = opt.near / xf.delta_l;
  g.l_near = std::max<int64_t>(1, int64_t(std::ceil(std::ldexp(near_grid, dp::D_FRAC))));
  g.half_w = fr.ws / 2;
  g.half_h = fr.hs / 2;
  if (opt.k_max < 0 || opt.k_max > dp::K_MAX_LIMIT)
    throw Error("--max-split must lie in 0.." + std::to_string(dp::K_MAX_LIMIT));
  g.k_max = opt.k_max;
  g.coverage_exact = opt.coverage_exact ? 1 : 0;
  // t_shift: the farthest point of the object from h must fit T (32 bits) in grid units^2.
  const double dmax = glm::length(fr.h_o) + opt.object_radius / xf.delta_l + 2.0;
  const double tmax = dmax * dmax;
  int shift = 0;
  while (std::ldexp(tmax, -shift) >= double(dp::T_MAX)) ++shift;
  g.t_shift = shift;
  return fr;
}

}  // namespace ptp::host
