#pragma once
// Camera, frame and the per-frame registers. The host works in world coordinates; the processor
// works in the object's grid coordinates. Once per frame the host brings h and the normals of the
// planes α, β and ε into object coordinates and loads them into dp::FrameRegs (the paper: one set
// of transforms per frame; all vertex work happens in object coordinates).
#include <string>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "hw/datapath/datapath.hpp"

namespace ptp::host {

struct CameraSpec {
  glm::dvec3 eye{0.0, 0.0, 5.0};   // h, world
  glm::dvec3 view{0.0, 0.0, -1.0}; // viewing direction (normal of ε), world; need not be unit
  glm::dvec3 up{0.0, 1.0, 0.0};    // world up hint
  double fov_deg = 45.0;           // horizontal field of view
  int width = 1024;                // pixels, even
  int height = 768;                // pixels, even
  int n_sub = 1;                   // supersampling degree N_sub = S*S, S a power of two
};

// Object grid → world: world = origin + delta_l * rot * grid.
struct ObjectTransform {
  glm::dvec3 origin{0.0};
  glm::dmat3 rot{1.0};
  double delta_l = 1.0;
};

struct FrameOptions {
  double near = 0.0;  // world distance along the view axis below which a vertex culls its triangle
  int k_max = 6;      // deepest Sierpinski split
  double object_radius = 0.0;  // world radius of a sphere about origin holding the object (t_shift)
  bool coverage_exact = false; // --coverage exact: the exact edge test on the eq. (8) ray (dp::claims)
};

// Everything derived from the camera for one frame.
struct Frame {
  CameraSpec cam;
  ObjectTransform xf;
  int S = 1;            // sub-rays per pixel per axis
  int ws = 0, hs = 0;   // sub-sample grid W*S x H*S
  double p_sub = 0.0;   // sub-pixel size at unit distance: 2 tan(fov/2) / (W*S)
  double fov_v_deg = 0.0;
  // World basis: f (view), z (screen Z axis, right, normal of β), y (screen Y axis, up, normal of α)
  glm::dvec3 f_w{0.0}, z_w{0.0}, y_w{0.0};
  // The same in object coordinates (h in grid units; directions unit length)
  glm::dvec3 h_o{0.0}, f_o{0.0}, z_o{0.0}, y_o{0.0};
  dp::FrameRegs regs;
  // World direction of the ray through sub-sample (col, row): f + a z + b y (not normalised).
  glm::dvec3 ray_dir(int col, int row) const;
};

// Validates the camera (even sizes, N_sub a square of a power of two, 0 < fov < 180, view and up
// not parallel, formats large enough) and builds the frame. Throws ptp::Error naming the problem.
Frame make_frame(const CameraSpec& cam, const ObjectTransform& xf, const FrameOptions& opt);

// S from N_sub (throws unless N_sub = S*S with S a power of two, S <= 16).
int supersample_per_axis(int n_sub);

// Vertical field of view from the horizontal one and the aspect ratio.
double vertical_fov_deg(double fov_h_deg, int width, int height);

}  // namespace ptp::host
