#pragma once
// `ptp compare A.fb B.fb`: error metrics between two frame buffers; and the render hook of
// `ptp render --reference exact-uts|classic|truth` / `--compare ...` (docs/accuracy.md).
#include <string>

#include <nlohmann/json.hpp>

#include "host/camera.hpp"
#include "host/scene.hpp"
#include "models/exact/metrics.hpp"
#include "models/fb/framebuffer.hpp"

namespace ptp {

struct RenderOptions;

struct CompareOptions {
  std::string a, b;      // .fb files (A: the model under test, B: the reference)
  std::string json;      // metrics as JSON
  std::string diff_png;  // prefix: PREFIX_coverage.png, PREFIX_depth.png, PREFIX_normal.png
};
nlohmann::json compare_files(const CompareOptions& opt);

// Difference images at pixel resolution (each atomically): coverage (grey both, red only A, blue
// only B, black neither, mixed over a pixel's samples), relative depth error (log scale 1e-6 ..
// 1e-1) and normal error (0 .. 10 degrees), the worst sample of each pixel. Returns the paths.
nlohmann::json write_diff_pngs(const exact::DiffFields& d, const std::string& prefix);

// Checks --reference / --compare / --truth-factor / --peer-speed before any heavy work.
void validate_exact_options(const RenderOptions& opt);

// Called by render() after the model ran: `fb` holds the model's frame buffer. With --reference
// the Embree frame replaces it (so --png/--fb write the reference) and the result gains its
// timings and the metrics of the model against it (and δ_P for exact-uts); with --compare the
// metrics of the written frame against that reference; with --peer-speed the speed comparison.
nlohmann::json exact_hook(const RenderOptions& opt, const host::PreparedScene& sc, const host::Frame& fr,
                          FrameBuffer& fb);

}  // namespace ptp
