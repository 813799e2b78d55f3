// End-to-end: `ptp render` on the default scene and on a real mesh; the outputs and the summary.
#include <catch2/catch.hpp>

#include <cstdio>
#include <fstream>

#include <glm/geometric.hpp>

#include "host/default_scene.hpp"
#include "models/reference/reference.hpp"
#include "tb/image.hpp"
#include "tb/render.hpp"
#include "test_util.hpp"

using namespace ptp;

namespace {
struct PixelCount {
  std::size_t background = 0, surface = 0;
};
PixelCount count_pixels(const Image& img) {
  PixelCount c;
  for (std::size_t i = 0; i < img.rgb.size(); i += 3) {
    const bool bg = img.rgb[i] == BACKGROUND_RGB[0] && img.rgb[i + 1] == BACKGROUND_RGB[1] &&
                    img.rgb[i + 2] == BACKGROUND_RGB[2];
    (bg ? c.background : c.surface)++;
  }
  return c;
}
const char* REQUIRED_KEYS[] = {"model", "width", "height", "supersample", "camera", "fixed_point",
                               "triangles_in", "triangles_processed", "hits", "samples_written",
                               "overflow_count", "fb_sha256", "wall_seconds"};

std::string tmp(const std::string& name) { return "ptp_test_" + name; }
}  // namespace

TEST_CASE("render the default scene: picture, frame buffer, summary", "[render]") {
  RenderOptions o;
  o.cam.width = 320;
  o.cam.height = 240;
  o.png = tmp("default.png");
  o.fb = tmp("default.fb");
  o.json = tmp("default.json");
  const RenderResult r = render(o);
  const nlohmann::json& j = r.summary;
  for (const char* k : REQUIRED_KEYS) CHECK(j.contains(k));
  CHECK(j["camera"]["world"].contains("eye"));
  CHECK(j["camera"]["object"].contains("eye"));
  CHECK(j["model"] == "fast");
  CHECK(j["overflow_count"] == 0);
  // eq. (1) holds on the generated surface
  CHECK(j["uts"]["longest_edge"].get<double>() <= j["uts"]["l_max"].get<double>());
  // every triangle accounted for
  const uint64_t in = j["triangles_in"], near = j["triangles_culled"]["near"],
                 degen = j["triangles_culled"]["degenerate"], split = j["triangles_split"];
  CHECK(in > 100000);
  // the stream's triangles are either sent (and enter the processor) or culled before the bus
  CHECK(in == j["cull"]["triangles_sent"].get<uint64_t>());
  CHECK(in + j["triangles_culled"]["frustum"].get<uint64_t>() + j["triangles_culled"]["backface"].get<uint64_t>() +
            j["triangles_culled"]["occlusion"].get<uint64_t>() ==
        j["uts"]["triangles"].get<uint64_t>());
  CHECK(j["triangles_culled"]["backface"].get<uint64_t>() > 0);  // the knot is closed
  CHECK(j["uts"]["stream"]["bits_per_triangle"].get<double>() > 0);
  CHECK(j["triangles_processed"].get<uint64_t>() == in - near - degen - split + j["split_children"].get<uint64_t>());
  // the picture has both background and surface
  const Image img = read_png(o.png);
  REQUIRE(img.width == 320);
  REQUIRE(img.height == 240);
  const PixelCount pc = count_pixels(img);
  CHECK(pc.background > 1000);
  CHECK(pc.surface > 1000);
  // the .fb file holds exactly the frame buffer the summary hashes
  const FrameBuffer back = read_fb_file(o.fb);
  CHECK(back.key == r.fb.key);
  CHECK(fb_sha256(back) == j["fb_sha256"].get<std::string>());
  CHECK(j["samples_written"].get<std::size_t>() == r.fb.samples_written());
  // the JSON file is the summary
  std::ifstream jf(o.json);
  const nlohmann::json jj = nlohmann::json::parse(jf);
  CHECK(jj["fb_sha256"] == j["fb_sha256"]);
  for (const std::string& f : {o.png, o.fb, o.json}) std::remove(f.c_str());
}

TEST_CASE("the frame buffer does not depend on the number of threads", "[render]") {
  RenderOptions o;
  o.cam.width = 256;
  o.cam.height = 192;
  o.cam.n_sub = 4;
  o.png.clear();
  o.threads = 1;
  const std::string one = render(o).summary["fb_sha256"];
  o.threads = 2;
  const std::string two = render(o).summary["fb_sha256"];
  o.threads = 7;
  const std::string seven = render(o).summary["fb_sha256"];
  CHECK(one == two);
  CHECK(one == seven);
}

TEST_CASE("render the Stanford bunny from ../shared/meshes", "[render][mesh]") {
  RenderOptions o;
  o.scene.mesh = test::shared_mesh("stanford_bunny.obj");
  o.cam.width = 256;
  o.cam.height = 192;
  o.png = tmp("bunny.png");
  o.json = tmp("bunny.json");
  o.fb = tmp("bunny.fb");
  const RenderResult r = render(o);
  const nlohmann::json& j = r.summary;
  for (const char* k : REQUIRED_KEYS) CHECK(j.contains(k));
  CHECK(j["mesh_load"]["triangles"].get<uint64_t>() == 69451);
  CHECK(j["uts"]["longest_edge"].get<double>() <= j["uts"]["l_max"].get<double>() * (1 + 1e-9));
  const PixelCount pc = count_pixels(read_png(o.png));
  CHECK(pc.background > 1000);
  CHECK(pc.surface > 1000);
  CHECK(j["hits"].get<uint64_t>() > 0);
  for (const std::string& f : {o.png, o.fb, o.json}) std::remove(f.c_str());
}

TEST_CASE("fast model against the double reference on the whole default scene", "[render][fixed_vs_double]") {
  for (int n_sub : {1, 4}) {
    RenderOptions o;
    o.cam.width = 160;
    o.cam.height = 120;
    o.cam.n_sub = n_sub;
    o.png.clear();
    const RenderResult r = render(o);
    // Same frame, same grid triangles, double arithmetic.
    const test::DefaultView view = test::default_view(o.cam);
    const host::PreparedScene& sc = view.sc;
    const host::CameraSpec& cam = view.cam;
    const host::FrameOptions& fo = view.fo;
    const host::Frame& fr = view.fr;
    ref::Config rc{cam.eye, fr.f_w, fr.z_w, fr.y_w, fr.p_sub, fr.ws, fr.hs, fo.near, fo.k_max};
    // the exact triangles the processor decodes from the stream, in world coordinates
    std::vector<glm::dvec3> pos;
    std::vector<std::array<uint32_t, 3>> tris;
    for (const auto& t : host::decode_triangles(sc.stream.view())) {
      const uint32_t base = uint32_t(pos.size());
      for (int q = 0; q < 3; ++q) pos.push_back(host::grid_to_world(sc.stream.xf, t[q].data()));
      tris.push_back({base, base + 1, base + 2});
    }
    const host::ObjectTransform& xf = sc.stream.xf;
    ref::FrameBuffer rfb;
    ref::render(rc, pos, tris, rfb);
    std::size_t both = 0, only_fixed = 0, only_ref = 0;
    double max_t_rel = 0;
    std::size_t other_surface = 0;
    for (std::size_t i = 0; i < rfb.t.size(); ++i) {
      const bool hf = r.fb.key[i] != dp::FB_EMPTY, hr = std::isfinite(rfb.t[i]);
      if (hf && hr) {
        ++both;
        const double tf = std::ldexp(double(dp::fb_key_t(r.fb.key[i])), r.fb.t_shift) * xf.delta_l * xf.delta_l;
        // Neighbouring triangles of one surface whose boxes both claim the ray have nearest
        // vertices within about one L_max: either may win, in fixed or in double. More than
        // that means another surface (a front/back decision flipped at this sample).
        const double dist = std::fabs(std::sqrt(tf) - std::sqrt(rfb.t[i])) / sc.uts.l_max;
        other_surface += dist > 1.0;
        max_t_rel = std::max(max_t_rel, std::fabs(tf - rfb.t[i]) / rfb.t[i]);
      } else if (hf) ++only_fixed;
      else if (hr) ++only_ref;
    }
    std::printf("default scene %dx%d N_sub=%d: samples hit by both %zu, only fixed %zu, only double %zu, "
                "max t rel %.3g, samples showing another surface %zu\n", cam.width, cam.height, n_sub, both,
                only_fixed, only_ref, max_t_rel, other_surface);
    CHECK(both > 1000);
    // coverage differs only where a vertex sits within the fixed-point error of a ray
    CHECK(double(only_fixed + only_ref) < 0.002 * double(both));
    CHECK(double(other_surface) < 0.002 * double(both));
  }
}
