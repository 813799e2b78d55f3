#pragma once
// From frame buffer to picture: shading of the stored (t, N) samples and resolution of the
// supersamples into pixels (docs/conventions.md, "Shading").
#include <cstdint>
#include <string>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "models/fb/framebuffer.hpp"

namespace ptp {

struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // 3 bytes per pixel, row-major from the top-left
};

// Background colour of pixels no sample of which hit a surface (sRGB bytes).
constexpr uint8_t BACKGROUND_RGB[3] = {26, 31, 41};

// Shades every sample with two-sided Lambert lighting (a headlight plus a key light from the
// upper left) using the stored face normal brought to world coordinates by rot, then averages
// the S x S samples of each pixel (box filter) in linear light and encodes sRGB.
Image shade(const FrameBuffer& fb, const glm::dmat3& rot, const glm::dvec3& view_w, const glm::dvec3& up_w,
            const glm::dvec3& right_w);

void write_png(const Image& img, const std::string& path);  // atomic; throws ptp::Error
Image read_png(const std::string& path);                     // throws ptp::Error

}  // namespace ptp
