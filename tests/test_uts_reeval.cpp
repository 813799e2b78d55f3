// Moving surfaces without re-preparation (host/uts_reeval.hpp): the traced refinement replayed,
// the re-evaluated UTS against a fresh preparation of the same deformed surface, eq. (1) per frame.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "host/encode.hpp"
#include "host/remesh.hpp"
#include "host/uts_reeval.hpp"
#include "icosahedron.hpp"
#include "models/util/error.hpp"
#include "tb/render.hpp"
#include "test_util.hpp"

using namespace ptp;

namespace {
const std::string kBunny = std::string(PTP_SOURCE_DIR) + "/../shared/meshes/stanford_bunny.obj";

// The stream's triangles in world coordinates, as a triangle soup.
host::Mesh world_soup(const host::EncodedStream& s) {
  host::Mesh m;
  for (const auto& t : host::decode_triangles(s.view())) {
    const uint32_t b = uint32_t(m.positions.size());
    for (const auto& v : t) m.positions.push_back(host::grid_to_world(s.xf, v.data()));
    m.triangles.push_back({b, b + 1, b + 2});
  }
  return m;
}

host::SceneOptions bunny_options(double amplitude) {
  host::SceneOptions so;
  so.mesh = kBunny;
  so.deform.amplitude = amplitude;
  return so;
}

host::CameraSpec small_camera() {
  host::CameraSpec cam;
  cam.width = 128;
  cam.height = 96;
  return cam;
}
}  // namespace

TEST_CASE("replaying a traced refinement gives the refinement, bit for bit", "[reeval]") {
  for (bool pn : {false, true}) {
    INFO("normal based " << pn);
    host::Mesh in = test::icosahedron();  // made irregular: no two edges tie for the longest
    for (std::size_t i = 0; i < in.positions.size(); ++i) in.positions[i] *= 1.0 + 0.05 * std::sin(double(i) + 0.5);
    const host::RefineOptions ro{pn, 60.0};
    host::Mesh once = in;
    host::RefineTrace tr;
    host::refine_to_edge_length(once, 0.13, 10000000, ro, &tr);
    REQUIRE(tr.parents.size() == once.positions.size() - in.positions.size());
    REQUIRE(tr.pass_begin.size() >= 3);
    CHECK(host::replay_refinement(in, tr) == once.positions);
    // Moved by a hair (so refinement splits the same edges): the replay is what refining the moved
    // input gives.
    host::Mesh moved = in;
    for (std::size_t i = 0; i < moved.positions.size(); ++i) moved.positions[i] *= 1.0 + 1e-7 * std::cos(double(i));
    host::Mesh fresh = moved;
    host::refine_to_edge_length(fresh, 0.13, 10000000, ro);
    REQUIRE(fresh.triangles == once.triangles);
    CHECK(host::replay_refinement(moved, tr) == fresh.positions);
    host::Mesh wrong = in;
    wrong.positions.pop_back();
    wrong.triangles.clear();
    CHECK_THROWS_AS(host::replay_refinement(wrong, tr), Error);
  }
}

TEST_CASE("an undeformed re-evaluation is the prepared stream and frame", "[reeval]") {
  const host::CameraSpec cam = small_camera();
  const host::DynamicScene dyn(bunny_options(0.05), cam);
  REQUIRE(dyn.reevaluable());
  const host::PreparedScene& base = dyn.prepared();
  host::ReevalReport rep;
  const host::PreparedScene again = dyn.frame(0.0, &rep);
  CHECK(rep.stretched_triangles == 0);
  CHECK(again.stream.words == base.stream.words);
  CHECK(again.stream.stats.bits == base.stream.stats.bits);
  REQUIRE(again.stream.chunks.size() == base.stream.chunks.size());
  for (std::size_t c = 0; c < base.stream.chunks.size(); ++c) {
    CHECK(again.stream.chunks[c].bit == base.stream.chunks[c].bit);
    CHECK(again.stream.chunks[c].triangles == base.stream.chunks[c].triangles);
    CHECK(again.stream.bounds[c] == base.stream.bounds[c]);
  }
  CHECK(again.bounds.lo == base.bounds.lo);
  CHECK(again.bounds.hi == base.bounds.hi);
  // The frame buffer of the same camera over both.
  auto render_fb = [&](const host::PreparedScene& sc) {
    host::MultiScene ms;
    host::SceneObject ob;
    ob.levels.push_back(sc);
    ob.name = sc.name;
    ob.bounds = ms.bounds = sc.bounds;
    ms.d_min = sc.uts.d_min;
    ms.objects.push_back(std::move(ob));
    RenderOptions o;
    o.cam = cam;
    o.png.clear();
    return render(o, &ms).summary["fb_sha256"].get<std::string>();
  };
  CHECK(render_fb(again) == render_fb(base));
}

TEST_CASE("a deformed re-evaluation: eq. (1) on every edge, close to a fresh preparation", "[reeval]") {
  const host::CameraSpec cam = small_camera();
  const host::DynamicScene dyn(bunny_options(0.1), cam);
  const host::PreparedScene& base = dyn.prepared();
  const double l_max = base.uts.l_max;
  host::ReevalReport rep;
  const host::PreparedScene moved = dyn.frame(0.3, &rep);
  INFO("stretched " << rep.stretched_triangles << " -> " << rep.split_triangles << ", longest " << rep.longest_edge / l_max);
  CHECK(rep.stretched_triangles > 0);                        // a 10 % wave stretches some edges past L_max
  CHECK(rep.split_triangles >= 2 * rep.stretched_triangles);  // each split at least in two
  CHECK(rep.longest_edge <= l_max);
  CHECK(moved.stream.stats.triangles == moved.uts_triangles);
  CHECK(moved.uts_triangles == base.uts_triangles - rep.stretched_triangles + rep.split_triangles);
  // Every decoded edge: L_max plus at most the quantisation of its two ends.
  const host::Mesh soup = world_soup(moved.stream);
  double longest = 0;
  for (const auto& t : soup.triangles)
    for (int k = 0; k < 3; ++k)
      longest = std::max(longest, glm::length(soup.positions[t[k]] - soup.positions[t[(k + 1) % 3]]));
  CHECK(longest <= l_max + std::sqrt(3.0) * base.uts.delta_l);
  host::validate_stream(moved.stream.view(), moved.stream.stats.strips, moved.stream.stats.triangles);
  // A fresh preparation of the same deformed surface at the same D_min.
  host::SceneOptions so = bunny_options(0.1);
  so.deform.phase = 0.3;
  so.d_min = base.uts.d_min;
  const host::PreparedScene fresh = host::prepare_scene(so, cam);
  const host::SurfaceDistance d = host::sampled_distance(soup, world_soup(fresh.stream), 20000);
  INFO("distance to the fresh preparation: max " << d.max() / l_max << " L_max, mean "
                                                 << d.a_to_b_mean / l_max << " / " << d.b_to_a_mean / l_max);
  // The two differ where the fresh refinement split other edges of the moved input: a stated
  // tolerance of L_max / 4 at most (the UTS's surface tolerance, docs/stream.md), 1 % on average.
  CHECK(d.max() <= 0.25 * l_max);
  CHECK(std::max(d.a_to_b_mean, d.b_to_a_mean) <= 0.01 * l_max);
  WARN("re-evaluated vs fresh: max " << d.max() / l_max << " L_max, mean " << d.a_to_b_mean / l_max << " L_max; "
       << rep.stretched_triangles << " of " << base.uts_triangles << " stretched");
}

TEST_CASE("the generated scene re-evaluated is the fresh preparation's triangles", "[reeval]") {
  // The default scene is made at L_max shrunk by the wave's stretch and deformed vertex by vertex,
  // so re-evaluation must give exactly the triangles a fresh preparation gives (in other strips).
  host::SceneOptions so;
  so.d_min = 3.0;
  so.deform.amplitude = 0.05;
  const host::CameraSpec cam = small_camera();
  const host::DynamicScene dyn(so, cam);
  host::ReevalReport rep;
  const host::PreparedScene moved = dyn.frame(0.3, &rep);
  CHECK(rep.stretched_triangles == 0);
  so.deform.phase = 0.3;
  const host::PreparedScene fresh = host::prepare_scene(so, cam);
  CHECK(moved.stream.xf.origin == fresh.stream.xf.origin);
  CHECK(moved.bounds.lo == fresh.bounds.lo);
  auto canonical = [](const host::EncodedStream& s) {
    auto tris = host::decode_triangles(s.view());
    for (auto& t : tris) std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    std::sort(tris.begin(), tris.end());
    return tris;
  };
  const auto a = canonical(moved.stream), b = canonical(fresh.stream);
  REQUIRE(a.size() == 99400);
  CHECK(a == b);
}

TEST_CASE("a sequence of vertex positions over one connectivity: a rigid move re-evaluated", "[reeval]") {
  const host::CameraSpec cam = small_camera();
  const host::DynamicScene dyn(bunny_options(0.0), cam);  // no wave: the positions are given
  const host::PreparedScene& base = dyn.prepared();
  const double l_max = base.uts.l_max;
  // Turned 30 degrees about y and moved: edge lengths are kept, so the UTS moves with it.
  const double c = std::cos(M_PI / 6), s = std::sin(M_PI / 6);
  const glm::dvec3 shift(0.3, -0.1, 0.2);
  auto move = [&](const glm::dvec3& p) { return glm::dvec3(c * p.x + s * p.z, p.y, -s * p.x + c * p.z) + shift; };
  host::Positions pos = dyn.input_positions();
  for (auto& p : pos) p = move(p);
  host::ReevalReport rep;
  const host::PreparedScene moved = dyn.frame_positions(pos, &rep);
  CHECK(rep.stretched_triangles <= 10);  // only rounding can tip an edge past L_max
  CHECK(rep.longest_edge <= l_max);
  host::Mesh expect = world_soup(base.stream);
  for (auto& p : expect.positions) p = move(p);
  const host::SurfaceDistance d = host::sampled_distance(world_soup(moved.stream), expect, 20000);
  CHECK(d.max() <= 2.0 * std::sqrt(3.0) * base.uts.delta_l);  // both quantised, each within sqrt(3)/2 dl
  pos.pop_back();
  CHECK_THROWS_AS(dyn.frame_positions(pos), Error);
  pos.push_back(glm::dvec3(std::nan(""), 0.0, 0.0));
  CHECK_THROWS_AS(dyn.frame_positions(pos), Error);
}
