#pragma once
// The frame buffer, one format for every model (fast, tlm, cycle) so fb_sha256 compares them.
// Sample (col, row) of the W*S x H*S sub-sample grid, row-major from the top-left, holds the key
// t << 32 | normal code (dp::fb_key); dp::FB_EMPTY marks a sample no triangle wrote.
// File format (.fb): docs/formats.md.
#include <cstdint>
#include <string>
#include <vector>

namespace ptp {

struct FrameBuffer {
  int width = 0, height = 0;  // pixels
  int S = 1;                  // sub-samples per pixel per axis
  int t_shift = 0;            // the frame's t register shift (t units = grid^2 * 2^t_shift)
  double delta_l = 1.0;       // world size of one grid unit (so t can be read in world units)
  std::vector<uint64_t> key;  // ws() * hs() samples

  int ws() const { return width * S; }
  int hs() const { return height * S; }
  void reset(int w, int h, int s);  // sizes and fills with FB_EMPTY
  std::size_t samples_written() const;  // samples that hold a surface
};

// SHA-256 (hex) of the sample payload exactly as stored in the .fb file (t, N per sample).
std::string fb_sha256(const FrameBuffer& fb);

void write_fb_file(const FrameBuffer& fb, const std::string& path);
FrameBuffer read_fb_file(const std::string& path);  // throws ptp::Error on a bad file

}  // namespace ptp
