#include "tb/image.hpp"

#include <cmath>
#include <cstring>
#include <png.h>

#include <glm/geometric.hpp>

#include "hw/datapath/datapath.hpp"
#include "models/util/atomic_file.hpp"
#include "models/util/error.hpp"

namespace ptp {

namespace {
double srgb_to_linear(uint8_t c) { return std::pow(c / 255.0, 2.2); }
uint8_t linear_to_srgb(double v) {
  v = std::min(1.0, std::max(0.0, v));
  return uint8_t(std::lround(255.0 * std::pow(v, 1.0 / 2.2)));
}
}  // namespace

Image shade(const FrameBuffer& fb, const glm::dmat3& rot, const glm::dvec3& view_w, const glm::dvec3& up_w,
            const glm::dvec3& right_w) {
  Image img;
  img.width = fb.width;
  img.height = fb.height;
  img.rgb.assign(std::size_t(3) * fb.width * fb.height, 0);
  const glm::dvec3 to_eye = -glm::normalize(view_w);
  const glm::dvec3 key = glm::normalize(to_eye + 0.7 * up_w - 0.6 * right_w);
  const glm::dvec3 albedo(0.80, 0.58, 0.38);
  const glm::dvec3 bg(srgb_to_linear(BACKGROUND_RGB[0]), srgb_to_linear(BACKGROUND_RGB[1]),
                      srgb_to_linear(BACKGROUND_RGB[2]));
  const int S = fb.S, ws = fb.ws();
  for (int py = 0; py < fb.height; ++py)
    for (int px = 0; px < fb.width; ++px) {
      glm::dvec3 acc(0.0);
      for (int sy = 0; sy < S; ++sy)
        for (int sx = 0; sx < S; ++sx) {
          const uint64_t k = fb.key[std::size_t(py * S + sy) * ws + (px * S + sx)];
          if (k == dp::FB_EMPTY) { acc += bg; continue; }
          int32_t c[3];
          dp::unpack_normal(dp::fb_key_normal(k), c);
          glm::dvec3 n = rot * glm::dvec3(c[0], c[1], c[2]);
          const double len = glm::length(n);
          n = len > 0 ? n / len : to_eye;
          if (glm::dot(n, to_eye) < 0) n = -n;  // two-sided: face the viewer
          const double i = 0.10 + 0.35 * std::max(0.0, glm::dot(n, to_eye)) + 0.55 * std::max(0.0, glm::dot(n, key));
          acc += albedo * i;
        }
      acc /= double(S * S);
      uint8_t* p = &img.rgb[3 * (std::size_t(py) * fb.width + px)];
      for (int q = 0; q < 3; ++q) p[q] = linear_to_srgb(acc[q]);
    }
  return img;
}

void write_png(const Image& img, const std::string& path) {
  png_image pi;
  std::memset(&pi, 0, sizeof pi);
  pi.version = PNG_IMAGE_VERSION;
  pi.width = png_uint_32(img.width);
  pi.height = png_uint_32(img.height);
  pi.format = PNG_FORMAT_RGB;
  png_alloc_size_t size = 0;
  if (!png_image_write_to_memory(&pi, nullptr, &size, 0, img.rgb.data(), 0, nullptr))
    throw Error("cannot encode PNG " + path + ": " + pi.message);
  std::vector<unsigned char> buf(size);
  if (!png_image_write_to_memory(&pi, buf.data(), &size, 0, img.rgb.data(), 0, nullptr))
    throw Error("cannot encode PNG " + path + ": " + pi.message);
  write_file_atomic(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(buf.data()), std::streamsize(size));
  });
}

Image read_png(const std::string& path) {
  png_image pi;
  std::memset(&pi, 0, sizeof pi);
  pi.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&pi, path.c_str())) throw Error("cannot read PNG " + path + ": " + pi.message);
  pi.format = PNG_FORMAT_RGB;
  Image img;
  img.width = int(pi.width);
  img.height = int(pi.height);
  img.rgb.resize(PNG_IMAGE_SIZE(pi));
  if (!png_image_finish_read(&pi, nullptr, img.rgb.data(), 0, nullptr))
    throw Error("cannot decode PNG " + path + ": " + pi.message);
  return img;
}

}  // namespace ptp
