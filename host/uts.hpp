#pragma once
// Ultimate triangulated surface (UTS): the parameters of eqs. (1), (15)-(19). Quantisation and the
// stream: host/encode.hpp.
#include <cstdint>
#include <vector>

#include "host/camera.hpp"
#include "host/mesh.hpp"

namespace ptp::host {

struct UtsParams {
  double d_min = 0.0;    // D_min, world units (eq. 15 by default)
  double gamma = 0.0;    // γ, radians (one pixel's angular size by default)
  double l_max = 0.0;    // L_max = 2 D_min tan(γ/2) (eq. 1)
  int m = 32;            // M, the vertex positioning coefficient (eq. 17)
  double delta_l = 0.0;  // Δl = L_max / M (eq. 17)
  double size = 0.0;     // l, the surface's largest linear size (eq. 15)
  double n_vertex = 0.0; // log2(l / Δl) (eq. 16)
  double n_offset = 0.0; // log2(L_max / Δl) = log2 M (eq. 18)
  double n_t_estimate = 0.0;  // eq. (19): S_surface / S_T, equilateral triangles of side L_max
};

// γ of one pixel at the centre of the screen: 2 atan(p/2), p = 2 tan(fov/2) / W.
double pixel_gamma(const CameraSpec& cam);
// D_min by eq. (15): size / (2 tan(θ/2)), θ the smaller of the two fields of view.
double dmin_eq15(double size, const CameraSpec& cam);
// Fills l_max, delta_l, n_vertex, n_offset, n_t_estimate from d_min, gamma, m, size, area.
UtsParams make_uts_params(double d_min, double gamma, int m, double size, double area);

// World position of a grid vertex. (Inline: quantize_mesh measures every vertex's error with it,
// and the call was 3 % of a moving frame's instructions.)
inline glm::dvec3 grid_to_world(const ObjectTransform& xf, const int32_t* v) {
  return xf.origin + xf.delta_l * (xf.rot * glm::dvec3(v[0], v[1], v[2]));
}

}  // namespace ptp::host
