// Scenes of several objects, levels of detail, camera paths and deforming surfaces (issue 8).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "host/scene.hpp"
#include "host/scene_json.hpp"
#include "models/util/error.hpp"
#include "tb/render.hpp"
#include "test_util.hpp"

using namespace ptp;

namespace {
std::string error_of(const std::string& text) {
  try {
    host::parse_scene_json(text);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}
RenderOptions small() {
  RenderOptions o;
  o.cam.width = 96;
  o.cam.height = 72;
  o.png.clear();
  o.quiet = true;
  o.threads = 2;
  return o;
}
}  // namespace

TEST_CASE("scene JSON: every bad field is named", "[scene][bad]") {
  CHECK(error_of("{").find("not valid JSON") != std::string::npos);
  CHECK(error_of("[]").find("must be a JSON object") != std::string::npos);
  CHECK(error_of("{}").find("missing field 'objects'") != std::string::npos);
  CHECK(error_of(R"({"objects": []})").find("non-empty array") != std::string::npos);
  CHECK(error_of(R"({"objects": [{}]})").find("objects[0]: missing field 'mesh'") != std::string::npos);
  CHECK(error_of(R"({"objects": [{"mesh": 3}]})").find("objects[0].mesh must be a string") != std::string::npos);
  CHECK(error_of(R"({"objects": [{"mesh": "default", "scale": 0}]})").find("objects[0].scale must be positive") !=
        std::string::npos);
  CHECK(error_of(R"({"objects": [{"mesh": "default", "scale": -2}]})").find("scale must be positive") != std::string::npos);
  CHECK(error_of(R"({"objects": [{"mesh": "default", "translate": [1, 2]}]})").find("array of three numbers") !=
        std::string::npos);
  CHECK(error_of(R"({"objects": [{"mesh": "default", "translate": [1, "a", 2]}]})").find("translate[1] must be a number") !=
        std::string::npos);
  CHECK(error_of(R"({"objects": [{"mesh": "default", "colour": 1}]})").find("unknown field 'colour'") != std::string::npos);
  CHECK(error_of(R"({"objects": [{"mesh": "default"}], "levels": 9})").find("levels must lie in 1..6") != std::string::npos);
  CHECK(error_of(R"({"objects": [{"mesh": "default"}], "levels": 1.5})").find("levels must be an integer") != std::string::npos);
  CHECK(error_of(R"({"objects": [{"mesh": "default"}], "d_min": -1})").find("d_min must be positive") != std::string::npos);
  CHECK(error_of(R"({"objects": [{"mesh": "default"}], "frames": 0})").find("frames must lie in") != std::string::npos);
  CHECK(error_of(R"({"objects": [{"mesh": "default"}], "camera": {"width": "wide"}})").find("camera.width must be an integer") !=
        std::string::npos);
  CHECK(error_of(R"({"objects": [{"mesh": "default", "deform_amplitude": 1}]})").find("deform_amplitude must lie") !=
        std::string::npos);
  CHECK(error_of(R"({"objects": [{"mesh": "default"}], "camera_path": [{"frame": 3, "eye": [0,0,1], "look_at": [0,0,0]},
        {"frame": 2, "eye": [0,0,1], "look_at": [0,0,0]}]})").find("larger than the previous key") != std::string::npos);
  CHECK(error_of(R"({"objects": [{"mesh": "default"}], "camera_path": [{"frame": 0, "eye": [0,0,1]}]})")
            .find("missing field 'look_at'") != std::string::npos);
  const host::SceneFile ok = host::parse_scene_json(
      R"({"objects": [{"mesh": "default"}, {"mesh": "a/b.obj", "scale": 2, "rotate_deg": [0, 90, 0]}], "m": 16})", "/x");
  REQUIRE(ok.objects.size() == 2);
  CHECK(ok.objects[0].mesh.empty());
  CHECK(ok.objects[1].mesh == "/x/a/b.obj");
  CHECK(ok.objects[1].place.scale == 2.0);
  CHECK(ok.objects[1].m == 16);
}

TEST_CASE("camera path and level choice: hand cases", "[scene]") {
  const std::vector<host::CameraKey> path = {{0, {0, 0, 10}, {0, 0, 0}}, {10, {10, 0, 10}, {0, 0, -10}}};
  CHECK(host::camera_at(path, -3).eye.x == 0.0);
  CHECK(host::camera_at(path, 5).eye.x == Approx(5.0));
  CHECK(host::camera_at(path, 5).look_at.z == Approx(-5.0));
  CHECK(host::camera_at(path, 40).eye.x == 10.0);
  // level k needs D_min 2^k S <= distance
  CHECK(host::choose_level(1.0, 1.0, 1, 4) == 0);
  CHECK(host::choose_level(1.99, 1.0, 1, 4) == 0);
  CHECK(host::choose_level(2.0, 1.0, 1, 4) == 1);
  CHECK(host::choose_level(7.9, 1.0, 1, 4) == 2);
  CHECK(host::choose_level(100.0, 1.0, 1, 4) == 3);  // the coarsest there is
  CHECK(host::choose_level(7.9, 1.0, 2, 4) == 1);    // supersampling needs finer triangles
  CHECK(host::choose_level(100.0, 1.0, 1, 1) == 0);
  host::Bounds b{{-1, -1, -1}, {1, 1, 1}};
  CHECK(host::distance_to_box({0, 0, 0}, b) == 0.0);
  CHECK(host::distance_to_box({0, 0, 5}, b) == Approx(4.0));
  CHECK(host::distance_to_box({4, 5, 1}, b) == Approx(5.0));
}

TEST_CASE("a scene of one object renders what --mesh renders; two objects merge by the depth rule", "[scene][render]") {
  // one object through a scene = the same object without one
  RenderOptions single = small();
  single.scene.d_min = 3.0;
  const RenderResult a = render(single);
  RenderOptions scene1 = small();
  scene1.scene.d_min = 3.0;
  host::SceneOptions knot;
  knot.d_min = 3.0;
  scene1.objects = {knot};
  const RenderResult b = render(scene1);
  CHECK(a.summary["fb_sha256"] == b.summary["fb_sha256"]);

  // two knots side by side: the pair's frame buffer is the sample-wise minimum of each alone
  host::SceneOptions left = knot, right = knot;
  left.place.translate = {-0.9, 0.0, 0.0};
  right.place.translate = {0.9, 0.0, -0.5};
  right.place.rotate_deg = {0.0, 40.0, 0.0};
  auto with = [&](std::vector<host::SceneOptions> objs) {
    RenderOptions o = small();
    o.scene.d_min = 3.0;
    o.objects = std::move(objs);
    o.eye = glm::dvec3(0.0, 0.0, 4.5);
    o.look_at = glm::dvec3(0.0, 0.0, 0.0);
    o.cull_backface = false;  // back faces claim silhouette samples differently per chunking
    return render(o);
  };
  const RenderResult l = with({left}), r = with({right}), both = with({left, right});
  REQUIRE(l.fb.t_shift == both.fb.t_shift);
  REQUIRE(r.fb.t_shift == both.fb.t_shift);
  std::size_t diff = 0;
  for (std::size_t i = 0; i < both.fb.key.size(); ++i) diff += both.fb.key[i] != std::min(l.fb.key[i], r.fb.key[i]);
  CHECK(diff == 0);
  CHECK(l.fb.samples_written() > 300);
  CHECK(r.fb.samples_written() > 300);
  CHECK(both.summary["objects"].size() == 2);
}

TEST_CASE("levels of detail: far objects stream a coarser level with the same coverage", "[scene][render]") {
  RenderOptions o = small();
  o.cam.width = 160;
  o.cam.height = 120;
  o.cam.fov_deg = 12;
  o.scene.d_min = 3.0;
  o.eye = glm::dvec3(0.0, 0.0, 25.0);  // ~24.6 from the box: level 3 (2^3 D_min = 24) is the coarsest that fits
  o.levels = 4;
  const RenderResult lod = render(o);
  o.levels = 1;
  const RenderResult fine = render(o);
  const auto& ob = lod.summary["objects"][0];
  CHECK(ob["level"] == 3);
  const uint64_t coarse_sent = lod.summary["triangles_in"], fine_sent = fine.summary["triangles_in"];
  CHECK(coarse_sent * 20 < fine_sent);  // 4^3 = 64 times fewer triangles at level 3
  const double w_lod = double(lod.fb.samples_written()), w_fine = double(fine.fb.samples_written());
  // Level 3's triangles are at eq. (1)'s limit here (about a pixel), level 0's eight times smaller:
  // the bounding-box test of eq. (7) dilates the silhouette of the coarser one a little (measured
  // 27 of 825 samples, all on the silhouette of the thin tube).
  std::printf("LOD coverage: level 3 %g samples, level 0 %g\n", w_lod, w_fine);
  CHECK(std::abs(w_lod - w_fine) <= 0.05 * w_fine);
  // the coarser grid's t is rescaled to the finest grid: depths agree where both hit
  std::size_t both = 0, close = 0;
  for (std::size_t i = 0; i < fine.fb.key.size(); ++i) {
    const uint64_t a = fine.fb.key[i], b = lod.fb.key[i];
    if (a == dp::FB_EMPTY || b == dp::FB_EMPTY) continue;
    ++both;
    // world distance: sqrt(t 2^t_shift) dl (t in units of the finest grid, whatever level wrote it)
    const double da = std::sqrt(std::ldexp(double(dp::fb_key_t(a)), fine.fb.t_shift)) * fine.fb.delta_l;
    const double db = std::sqrt(std::ldexp(double(dp::fb_key_t(b)), lod.fb.t_shift)) * lod.fb.delta_l;
    close += std::abs(da - db) <= 0.01 * da;
  }
  CHECK(both > 500);
  CHECK(close >= both * 95 / 100);
}

TEST_CASE("sequences: a camera path renders frame by frame; a deforming surface is re-evaluated every frame",
          "[scene][render][frames]") {
  RenderOptions o = small();
  o.scene.d_min = 3.0;
  o.frames = 3;
  o.camera_path = {{0, {0.0, 0.0, 4.0}, {0.0, 0.0, 0.0}}, {2, {1.0, 0.5, 5.0}, {0.0, 0.0, 0.0}}};
  const nlohmann::json seq = render_sequence(o);
  REQUIRE(seq["per_frame"].size() == 3);
  CHECK(seq["dynamic"] == false);
  // frame 1 is the single render at the interpolated key
  RenderOptions one = small();
  one.scene.d_min = 3.0;
  one.eye = glm::dvec3(0.5, 0.25, 4.5);
  one.look_at = glm::dvec3(0.0);
  CHECK(render(one).summary["fb_sha256"] == seq["per_frame"][1]["fb_sha256"]);
  CHECK(seq["per_frame"][0]["fb_sha256"] != seq["per_frame"][2]["fb_sha256"]);

  RenderOptions d = small();
  d.scene.d_min = 3.0;
  d.frames = 2;
  d.scene.deform.amplitude = 0.05;
  d.png = "test_scene_dyn.png";
  const nlohmann::json dyn = render_sequence(d);
  CHECK(dyn["dynamic"] == true);
  CHECK(dyn["reevaluated"] == true);  // one object, one level: prepared once, re-evaluated
  CHECK(dyn["per_frame"][0]["fb_sha256"] != dyn["per_frame"][1]["fb_sha256"]);
  CHECK(dyn["per_frame"][1]["prep_seconds"].get<double>() > 0.0);
  for (const char* f : {"test_scene_dyn_0000.png", "test_scene_dyn_0001.png"}) {
    std::ifstream in(f);
    CHECK(in.good());
    std::remove(f);
  }
  // the deformed surface still satisfies eq. (1)
  host::SceneOptions so;
  so.d_min = 3.0;
  so.deform.amplitude = 0.1;
  so.deform.phase = 0.3;
  host::CameraSpec cam;
  cam.width = 96;
  cam.height = 72;
  const host::PreparedScene ps = host::prepare_scene(so, cam);
  CHECK(ps.longest_edge <= ps.uts.l_max);
}
