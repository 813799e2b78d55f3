// Occlusion culling of chunks before the bus (issue 16): the pyramid's bound, the chunk's bound
// against what the chunk really writes, and the two passes' frame buffer against the unculled one,
// bit for bit, whatever pass 1 was given.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include <unistd.h>

#include "host/occlusion.hpp"
#include "host/scene_json.hpp"
#include "models/fast/fast_model.hpp"
#include "tb/render.hpp"
#include "test_util.hpp"

using namespace ptp;

namespace {
RenderOptions small(int w = 128, int h = 96) {
  RenderOptions o;
  o.cam.width = w;
  o.cam.height = h;
  o.png.clear();
  o.quiet = true;
  o.threads = 2;
  o.occlusion = true;
  return o;
}

FrameBuffer random_fb(int w, int h, uint32_t seed, double empty_share) {
  FrameBuffer fb;
  fb.reset(w, h, 1);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (uint64_t& k : fb.key)
    if (u(rng) >= empty_share) k = dp::fb_key(uint32_t(rng() % 100000), uint32_t(rng() | 1));
  return fb;
}
}  // namespace

TEST_CASE("depth pyramid: never below the rectangle's largest t, exact on small rectangles", "[occlusion]") {
  const FrameBuffer fb = random_fb(97, 61, 7, 0.02);  // odd sizes: partial cells at the borders
  const host::DepthPyramid p = host::build_pyramid(fb);
  REQUIRE(p.w[0] == 97);
  REQUIRE(p.w.back() == 1);
  REQUIRE(p.h.back() == 1);
  std::mt19937 rng(3);
  int exact = 0, small_rects = 0;
  for (int k = 0; k < 3000; ++k) {
    int c0 = int(rng() % 97), c1 = int(rng() % 97), r0 = int(rng() % 61), r1 = int(rng() % 61);
    if (k % 2) c1 = std::min(96, c0 + int(rng() % 6)), r1 = std::min(60, r0 + int(rng() % 6));
    if (c1 < c0) std::swap(c0, c1);
    if (r1 < r0) std::swap(r0, r1);
    uint32_t truth = 0;
    for (int r = r0; r <= r1; ++r)
      for (int c = c0; c <= c1; ++c) truth = std::max(truth, dp::fb_key_t(fb.key[std::size_t(r) * 97 + c]));
    const uint32_t got = p.max_t(c0, r0, c1, r1);
    REQUIRE(got >= truth);
    if (c1 - c0 < 8 && r1 - r0 < 8) {
      ++small_rects;
      exact += got == truth;
    }
  }
  CHECK(small_rects > 1000);
  CHECK(exact == small_rects);  // level 0 answers small rectangles exactly
  // An empty sample has t 0xFFFFFFFF: no chunk is behind it.
  CHECK(p.max_t(0, 0, 96, 60) == 0xFFFFFFFFu);
}

TEST_CASE("chunk_behind: strictly behind only; equal t or an empty sample keeps the chunk", "[occlusion]") {
  FrameBuffer fb;
  fb.reset(16, 16, 1);
  for (uint64_t& k : fb.key) k = dp::fb_key(1000, 5);
  const host::DepthPyramid p = host::build_pyramid(fb);
  host::ChunkFootprint f;
  f.on_screen = true;
  f.c0 = 2, f.r0 = 3, f.c1 = 9, f.r1 = 12;
  const int shift = 0;
  // min_r2 in R^2 units (2 * R.frac_bits fraction bits): t_lower = 1000 exactly, then 1001
  f.min_r2 = (unsigned __int128)1000 << (2 * dp::R.frac_bits);
  CHECK(host::chunk_t_lower(f, shift) == 1000);
  CHECK_FALSE(host::chunk_behind(f, shift, p));  // equal t: its smaller normal code could win
  f.min_r2 = (unsigned __int128)1001 << (2 * dp::R.frac_bits);
  CHECK(host::chunk_behind(f, shift, p));
  fb.key[5 * 16 + 9] = dp::FB_EMPTY;  // one sample of the rectangle unwritten
  CHECK_FALSE(host::chunk_behind(f, shift, host::build_pyramid(fb)));
  f.on_screen = false;  // reaches no sample: nothing to lose
  CHECK(host::chunk_behind(f, shift, host::build_pyramid(fb)));
}

TEST_CASE("chunk footprint: every sample a chunk writes lies in its rectangle, at t >= its bound", "[occlusion]") {
  host::CameraSpec cam;
  cam.width = 96;
  cam.height = 72;
  for (int view = 0; view < 2; ++view) {
    test::DefaultView v = test::default_view(cam);
    if (view == 1) {  // close and oblique: corners off screen, long boxes, splits
      v.cam.eye = v.cam.eye * 0.45 + glm::dvec3(0.6, 0.3, 0.0);
      v.cam.view = -v.cam.eye;
      v.fr = host::make_frame(v.cam, v.sc.stream.xf, v.fo);
    }
    const host::EncodedStream& es = v.sc.stream;
    uint64_t writes = 0, checked = 0;
    const std::size_t every = std::max<std::size_t>(1, es.chunks.size() / 60);  // about 60 chunks
    for (std::size_t c = 0; c < es.chunks.size(); c += every) {
      const host::ChunkFootprint fp = host::chunk_footprint(es.bounds[c], v.fr.regs);
      const uint32_t tlo = host::chunk_t_lower(fp, v.fr.regs.t_shift);
      FrameBuffer fb;
      fb.reset(v.cam.width, v.cam.height, v.fr.S);
      dp::StreamView one = es.view();
      one.chunks = &es.chunks[c];
      one.n_chunks = 1;
      fast::run(v.fr.regs, one, fb, 1);
      ++checked;
      for (int r = 0; r < fb.hs(); ++r)
        for (int col = 0; col < fb.ws(); ++col) {
          const uint64_t k = fb.key[std::size_t(r) * fb.ws() + col];
          if (k == dp::FB_EMPTY) continue;
          ++writes;
          REQUIRE(fp.on_screen);
          REQUIRE(col >= fp.c0);
          REQUIRE(col <= fp.c1);
          REQUIRE(r >= fp.r0);
          REQUIRE(r <= fp.r1);
          REQUIRE(dp::fb_key_t(k) >= tlo);
        }
    }
    CHECK(checked > 50);
    CHECK(writes > 1000);
  }
}

TEST_CASE("two passes: the frame buffer equals the unculled one, whatever pass 1 was given", "[occlusion][render]") {
  RenderOptions o = small();
  o.scene.d_min = 3.0;
  o.eye = glm::dvec3(0.3, 0.2, 3.2);  // the knot's tube crosses itself: some chunks hide behind others
  o.look_at = glm::dvec3(0.0);
  o.cull_backface = false;             // more chunks to hide (back faces behind front ones)
  o.occlusion_readback_factor = 0.0;   // a second pass however few bytes it saves
  RenderOptions off = o;
  off.occlusion = false;
  const RenderResult ref = render(off);
  const host::MultiScene ms = prepare_for(o, o.cam);
  // previous frames: none, the frame itself, a wrong one (everything near: all of pass 1 deferred),
  // one where nothing is hidden (all in pass 1), one from another viewpoint
  FrameBuffer near_fb = ref.fb, far_fb = ref.fb;
  for (uint64_t& k : near_fb.key) k = dp::fb_key(0, 1);
  for (uint64_t& k : far_fb.key) k = dp::FB_EMPTY;
  RenderOptions other = off;
  other.eye = glm::dvec3(-2.0, 1.0, 2.5);
  const FrameBuffer other_fb = render(other, &ms).fb;
  struct Case {
    const char* name;
    const FrameBuffer* prev;
  } cases[] = {{"first frame", nullptr}, {"same frame", &ref.fb}, {"all near", &near_fb},
               {"all empty", &far_fb}, {"other view", &other_fb}};
  uint64_t occluded_any = 0;
  for (const Case& c : cases) {
    INFO(c.name);
    host::DepthPyramid carry;
    if (c.prev) carry = host::build_pyramid(*c.prev);
    const RenderResult r = render(o, &ms, &carry);
    CHECK(r.summary["fb_sha256"] == ref.summary["fb_sha256"]);
    CHECK(r.fb.key == ref.fb.key);
    const uint64_t sent = r.summary["triangles_in"], all = ref.summary["triangles_in"];
    const nlohmann::json& oc = r.summary["occlusion"];
    CHECK(sent <= all);
    CHECK(sent + oc["triangles_occluded"].get<uint64_t>() == all);
    CHECK(oc["triangles_pass1"].get<uint64_t>() + oc["triangles_pass2"].get<uint64_t>() == sent);
    CHECK(r.summary["triangles_culled"]["occlusion"] == oc["triangles_occluded"]);
    occluded_any += oc["triangles_occluded"].get<uint64_t>();
    if (c.prev == &near_fb) CHECK(oc["triangles_pass1"] == 0);
    if (c.prev == &far_fb) CHECK(oc["second_pass"] == false);
    // the next frame's pyramid is this frame's read-back
    CHECK(carry.w[0] == r.fb.ws());
  }
  CHECK(occluded_any > 0);  // the view has hidden chunks (else the test would prove nothing)
}

TEST_CASE("two passes: a scene of several objects and its camera path, with and without occlusion",
          "[occlusion][render][frames]") {
  const std::string file = std::string(PTP_SOURCE_DIR) + "/scripts/scenes/knots_and_bunny.json";
  const host::SceneFile sf = host::load_scene_json(file);
  RenderOptions o = small(96, 72);
  apply_scene_file(sf, o, [](const char* f) { return std::string(f) == "--width" || std::string(f) == "--height"; });
  o.frames = 6;  // the path's 24 frames sampled: keys are interpolated by frame number
  o.occlusion_readback_factor = 0.0;
  o.camera_path = sf.camera_path;
  for (auto& k : o.camera_path) k.frame = k.frame * 5 / 23;
  RenderOptions off = o;
  off.occlusion = false;
  const nlohmann::json a = render_sequence(o), b = render_sequence(off);
  REQUIRE(a["per_frame"].size() == 6);
  uint64_t occluded = 0, from_previous = 0;
  for (std::size_t f = 0; f < 6; ++f) {
    INFO("frame " << f);
    const nlohmann::json &x = a["per_frame"][f], &y = b["per_frame"][f];
    CHECK(x["fb_sha256"] == y["fb_sha256"]);
    CHECK(x["triangles_in"].get<uint64_t>() <= y["triangles_in"].get<uint64_t>());
    occluded += x["occlusion"]["triangles_occluded"].get<uint64_t>();
    from_previous += x["occlusion"]["pass1_from"] == "previous frame";
  }
  CHECK(from_previous == 5);  // every frame after the first starts from its predecessor's read-back
  CHECK(occluded > 0);
  CHECK(a["totals"]["triangles_sent"].get<uint64_t>() < b["totals"]["triangles_sent"].get<uint64_t>());
}

TEST_CASE("two passes: a second pass is declined when its chunks weigh less than the read-back", "[occlusion][render]") {
  RenderOptions o = small();
  o.scene.d_min = 3.0;
  const RenderResult forced = [&] {
    RenderOptions f = o;
    f.occlusion_readback_factor = 0.0;
    return render(f);
  }();
  const nlohmann::json& fo = forced.summary["occlusion"];
  REQUIRE(fo["second_pass"] == true);  // a first frame: the occluder pass, then the rest
  o.occlusion_readback_factor = 1e9;
  const RenderResult r = render(o);
  const nlohmann::json& oc = r.summary["occlusion"];
  CHECK(oc["second_pass"] == false);
  CHECK(oc["second_pass_declined"] == true);
  CHECK(oc["triangles_pass2"] == 0);
  CHECK(r.summary["fb_sha256"] == forced.summary["fb_sha256"]);
  CHECK(oc["readbacks"] == 1);
}

#ifndef PTP_BIN
#define PTP_BIN "ptp"
#endif

TEST_CASE("tlm: a two-pass frame pays its stream, both read-backs and the host's work, in sequence", "[occlusion][tlm]") {
  // A bus-bound frame on a 100 MB/s bus: the frame takes the bytes over the wires in turn (pass 1's
  // stream, the mid-frame read-back, the host, pass 2's stream, the final read-back).
  // Its files live in a private temporary folder, not in the working directory (a run from the
  // repository root once left them there to be committed).
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("ptp_test_occlusion_tlm_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  struct Cleanup {
    fs::path d;
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(d, ec);
    }
  } cleanup{dir};
  const std::string bus = (dir / "slow_bus.json").string();
  {
    std::ofstream f(bus);
    f << R"({"name": "slow", "width_bits": 8, "transfer_rate_mts": 100})";
  }
  auto run = [&](const std::string& extra, const std::string& tag) {
    const std::string out = (dir / ("tlm_" + tag + ".json")).string();
    const test::Run r = test::run(std::string("'") + PTP_BIN + "' render --width 160 --height 120 --model tlm --bus '" +
                                  bus + "' --png '' " + extra + " --json '" + out + "'");
    INFO(r.out.substr(0, 2000));
    REQUIRE(r.rc == 0);
    std::ifstream in(out);
    REQUIRE(in);
    return nlohmann::json::parse(in);
  };
  const nlohmann::json two = run("--occlusion --occlusion-defer 0", "two"), one = run("--no-occlusion", "one");
  CHECK(two["fb_sha256"] == one["fb_sha256"]);
  const nlohmann::json& oc = two["occlusion"];
  REQUIRE(oc["second_pass"] == true);
  const uint64_t fb_bytes = 160 * 120 * 8;
  CHECK(oc["readbacks"] == 2);
  CHECK(oc["readback_bytes_extra"] == fb_bytes);
  const nlohmann::json &d2 = two["bus_detail"], &d1 = one["bus_detail"];
  CHECK(d2["fb_payload_received"] == 2 * fb_bytes);
  CHECK(d1["fb_payload_received"] == fb_bytes);
  CHECK(two["bound_by"] == "bus");
  const double host = oc["host_seconds_modelled"];
  CHECK(host > 0.0);
  for (const nlohmann::json* j : {&two, &one}) {
    const nlohmann::json& d = (*j)["bus_detail"];
    const double wires = double(d["down_sent_bytes"].get<uint64_t>() + d["up_sent_bytes"].get<uint64_t>()) / 100e6;
    const double h = (*j)["occlusion"]["host_seconds_modelled"];
    INFO(d.dump());
    CHECK((*j)["frame_seconds"].get<double>() == Approx(wires + h).epsilon(0.03));
  }
  // what occlusion saved on the stream against the read-back it added: never more triangles; the
  // input packets merge runs of consecutive chunks (docs/hw.md), and two passes break runs, so
  // the down bytes may grow by a descriptor and a padding beat per run broken (+0.5 % here)
  CHECK(two["cull"]["triangles_sent"].get<uint64_t>() <= one["cull"]["triangles_sent"].get<uint64_t>());
  CHECK(double(d2["down_sent_bytes"].get<uint64_t>()) <= 1.02 * double(d1["down_sent_bytes"].get<uint64_t>()));
}
