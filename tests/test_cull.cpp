// Skipping what a frame does not need (issue 8): chunk bounds and normal cones, the frustum test
// (never changes the picture) and the facing test (only back faces of closed surfaces).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>

#include <glm/geometric.hpp>

#include "host/cull.hpp"
#include "host/encode.hpp"
#include "host/scene.hpp"
#include "host/uts_file.hpp"
#include "models/fast/fast_model.hpp"
#include "models/util/error.hpp"
#include "tb/render.hpp"
#include "test_util.hpp"

using namespace ptp;
using Tri = std::array<std::array<int32_t, 3>, 3>;

namespace {
// A closed icosphere of radius ~r grid units (outward winding), refined flat to small triangles.
host::GridMesh sphere_grid(double radius, double edge) {
  host::Mesh ico;
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  ico.positions = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                   {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  ico.triangles = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                   {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                   {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (auto& p : ico.positions) p = glm::normalize(p) * radius;
  host::refine_to_edge_length(ico, edge, 10000000, host::RefineOptions{false, 60.0});
  for (auto& p : ico.positions) p = glm::normalize(p) * radius;
  return host::quantize_mesh(ico, 1.0);
}

host::Frame frame_at(const glm::dvec3& eye, const glm::dvec3& look, int w = 160, int h = 120) {
  host::CameraSpec cam;
  cam.eye = eye;
  cam.view = look - eye;
  cam.width = w;
  cam.height = h;
  cam.fov_deg = 45;
  host::ObjectTransform xf;  // grid = world
  return host::make_frame(cam, xf, host::FrameOptions{0.5, 6, 400.0});
}

// (p - h).n for every vertex of every triangle of chunk c (exact geometry, double).
bool every_triangle_faces_away(const host::EncodedStream& es, std::size_t c, const host::Frame& fr) {
  host::EncodedStream one;
  dp::StreamView v = es.view();
  v.chunks = &es.chunks[c];
  v.n_chunks = 1;
  for (const Tri& t : host::decode_triangles(v)) {
    const glm::dvec3 a(t[0][0], t[0][1], t[0][2]), b(t[1][0], t[1][1], t[1][2]), cc(t[2][0], t[2][1], t[2][2]);
    const glm::dvec3 n = glm::cross(b - a, cc - a);
    if (glm::dot(n, n) == 0.0) continue;
    for (const glm::dvec3& p : {a, b, cc})
      if (!(glm::dot(p - fr.h_o, n) > 0.0)) return false;
  }
  return true;
}
}  // namespace

TEST_CASE("chunks: bounds hold their triangles, cones hold their normals, closed and oriented", "[cull]") {
  const host::GridMesh gm = sphere_grid(200.0, 12.0);
  host::EncodeOptions eo;
  eo.chunk_triangles = 500;
  eo.cone_deg = 15.0;
  eo.chunk_min_triangles = 0;  // the cone alone bounds a chunk here (the minimum is checked below)
  const host::EncodedStream es = host::encode(gm, eo);
  REQUIRE(es.bounds.size() == es.chunks.size());
  CHECK(es.chunks.size() > 20);
  CHECK(es.closed);
  CHECK(es.orientation == 1);
  uint64_t tris = 0;
  for (std::size_t c = 0; c < es.chunks.size(); ++c) {
    const host::ChunkBounds& b = es.bounds[c];
    tris += es.chunks[c].triangles;
    CHECK(es.chunks[c].triangles <= 500);
    dp::StreamView v = es.view();
    v.chunks = &es.chunks[c];
    v.n_chunks = 1;
    const glm::dvec3 axis(b.axis[0], b.axis[1], b.axis[2]);
    for (const Tri& t : host::decode_triangles(v)) {
      for (const auto& p : t)
        for (int q = 0; q < 3; ++q) {
          CHECK(p[q] >= b.lo[q]);
          CHECK(p[q] <= b.hi[q]);
        }
      const glm::dvec3 a(t[0][0], t[0][1], t[0][2]), bb(t[1][0], t[1][1], t[1][2]), cc(t[2][0], t[2][1], t[2][2]);
      const glm::dvec3 n = glm::cross(bb - a, cc - a);
      if (glm::length(n) > 0) CHECK(glm::dot(glm::normalize(n), axis) / glm::length(axis) >= double(b.cos_half));
    }
    // the cone is no wider than twice the growth limit (every normal within 15° of the seed's)
    CHECK(double(b.cos_half) >= std::cos(2 * 15.0 * M_PI / 180.0) - 1e-6);
  }
  CHECK(tris == gm.tri.size());
  // With a minimum of 256 triangles a patch grows past the cone: fewer chunks, wider cones, and
  // the cones still hold every normal of their chunk.
  {
    host::EncodeOptions em = eo;
    em.chunk_min_triangles = 256;
    const host::EncodedStream ms = host::encode(gm, em);
    CHECK(ms.chunks.size() < es.chunks.size());
    // and a patch left smaller (a pocket between earlier patches, with no free neighbour to grow
    // into) joins a neighbouring patch with room: few chunks stay below the minimum (without the
    // joining, 204 of 271 here).
    std::size_t small = 0;
    for (const dp::ChunkEntry& c : ms.chunks) small += c.triangles < 256;
    INFO(ms.chunks.size() << " chunks, " << small << " below 256 triangles");
    CHECK(small * 20 <= ms.chunks.size());
    for (std::size_t c = 0; c < ms.chunks.size(); ++c) {
      dp::StreamView v = ms.view();
      v.chunks = &ms.chunks[c];
      v.n_chunks = 1;
      const host::ChunkBounds& b = ms.bounds[c];
      const glm::dvec3 axis(b.axis[0], b.axis[1], b.axis[2]);
      for (const Tri& t : host::decode_triangles(v)) {
        const glm::dvec3 a(t[0][0], t[0][1], t[0][2]), bb(t[1][0], t[1][1], t[1][2]), cc(t[2][0], t[2][1], t[2][2]);
        const glm::dvec3 n = glm::cross(bb - a, cc - a);
        if (glm::length(n) > 0) CHECK(glm::dot(glm::normalize(n), axis) / glm::length(axis) >= double(b.cos_half));
      }
    }
  }
  // Flipped winding: still closed, normals point in.
  host::GridMesh flipped = gm;
  for (auto& t : flipped.tri) std::swap(t[1], t[2]);
  const host::EncodedStream ef = host::encode(flipped, eo);
  CHECK(ef.closed);
  CHECK(ef.orientation == -1);
  // A hole: not closed, so no facing culls.
  host::GridMesh open = gm;
  open.tri.pop_back();
  const host::EncodedStream eopen = host::encode(open, eo);
  CHECK_FALSE(eopen.closed);
  CHECK(eopen.orientation == 0);
  const host::Frame fr = frame_at({0, 0, 900}, {0, 0, 0});
  const host::CulledStream cu = host::cull_chunks(eopen, fr, 0.5, host::CullOptions{});
  CHECK(cu.stats.chunks_backface == 0);
  CHECK_FALSE(cu.stats.backface_applied);
}

TEST_CASE("facing test: hand cases and exact geometry", "[cull]") {
  // A flat patch in z = 0 facing +z, 10 x 10 grid units about the origin.
  host::ChunkBounds b;
  b.lo[0] = b.lo[1] = -5; b.hi[0] = b.hi[1] = 5; b.lo[2] = b.hi[2] = 0;
  b.axis[2] = 1.f;
  b.cos_half = 1.f;
  CHECK_FALSE(host::chunk_faces_away(b, frame_at({0, 0, 100}, {0, 0, 0}), 1));   // seen from the front
  CHECK(host::chunk_faces_away(b, frame_at({0, 0, -100}, {0, 0, 0}), 1));        // from behind
  CHECK_FALSE(host::chunk_faces_away(b, frame_at({0, 0, -100}, {0, 0, 0}), -1)); // inward normals: front
  CHECK_FALSE(host::chunk_faces_away(b, frame_at({0, 0, -100}, {0, 0, 0}), 0));  // unknown orientation
  // A plane seen from behind faces away at any angle, even almost edge-on.
  CHECK(host::chunk_faces_away(b, frame_at({200, 0, -1}, {0, 0, 0}), 1));
  // A 30° cone from behind: every normal faces away while angle(p - h, axis) + 30° < 90° at all
  // corners. From (1000, 0, -600) the angle is 58.9°..59.2° over the patch: culled.
  b.cos_half = float(std::cos(30.0 * M_PI / 180.0));
  CHECK(host::chunk_faces_away(b, frame_at({1000, 0, -600}, {0, 0, 0}), 1));
  // From (20, 0, -12) the centre is at 59.0° (would pass) but the far corner (-5, y, 0) at 64.4°:
  // a normal tilted 30° towards h sees it from the front. Not culled.
  CHECK_FALSE(host::chunk_faces_away(b, frame_at({20, 0, -12}, {0, 0, 0}), 1));
  CHECK_FALSE(host::chunk_faces_away(b, frame_at({1000, 0, -560}, {0, 0, 0}), 1));  // 60.7° + 30° > 90°

  // Random cameras around a sphere: every chunk the test culls has only back-facing triangles.
  const host::GridMesh gm = sphere_grid(200.0, 15.0);
  host::EncodeOptions eo;
  eo.chunk_triangles = 300;
  const host::EncodedStream es = host::encode(gm, eo);
  std::mt19937 rng(7);
  std::normal_distribution<double> nd;
  uint64_t culled = 0, total = 0;
  for (int k = 0; k < 12; ++k) {
    const glm::dvec3 dir = glm::normalize(glm::dvec3(nd(rng), nd(rng), nd(rng)));
    const double dist = 250.0 + 800.0 * std::abs(nd(rng));
    const host::Frame fr = frame_at(dir * dist, {0, 0, 0});
    for (std::size_t c = 0; c < es.chunks.size(); ++c) {
      ++total;
      if (!host::chunk_faces_away(es.bounds[c], fr, es.orientation)) continue;
      ++culled;
      REQUIRE(every_triangle_faces_away(es, c, fr));
    }
  }
  std::printf("facing test on a sphere: %llu of %llu chunk views culled\n", (unsigned long long)culled,
              (unsigned long long)total);
  CHECK(culled > total / 4);  // a sphere seen from outside shows less than half of itself
}

TEST_CASE("frustum test: culled chunks cannot write a sample", "[cull]") {
  const host::GridMesh gm = sphere_grid(200.0, 15.0);
  host::EncodeOptions eo;
  eo.chunk_triangles = 200;
  const host::EncodedStream es = host::encode(gm, eo);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  uint64_t culled = 0;
  for (int k = 0; k < 10; ++k) {
    // Close to the sphere, looking past it: much of it is off screen or behind h.
    const glm::dvec3 eye(u(rng) * 150, u(rng) * 150, 230.0 + 100 * u(rng));
    const glm::dvec3 look = eye + glm::dvec3(u(rng) * 300, u(rng) * 300, -150.0);
    const host::Frame fr = frame_at(eye, look, 64, 48);
    for (std::size_t c = 0; c < es.chunks.size(); ++c) {
      if (!host::chunk_outside_frustum(es.bounds[c], fr, 0.5)) continue;
      ++culled;
      dp::StreamView v = es.view();
      v.chunks = &es.chunks[c];
      v.n_chunks = 1;
      FrameBuffer fb;
      fb.reset(64, 48, 1);
      const fast::Result r = fast::run(fr.regs, v, fb, 1);
      INFO("camera " << k << " chunk " << c);
      REQUIRE(fb.samples_written() == 0);
      CHECK(r.counters.triangles_in == es.chunks[c].triangles);
    }
  }
  CHECK(culled > 50);
}

TEST_CASE("render: frustum culling keeps fb_sha256; the summary accounts for every triangle", "[cull][render]") {
  RenderOptions o;
  o.cam.width = 128;
  o.cam.height = 96;
  o.png.clear();
  o.threads = 2;
  o.quiet = true;
  o.cull_backface = false;
  // A view that shows part of the object: the eye close in front, looking off to one side.
  o.eye = glm::dvec3(0.3, 0.2, 1.2);
  o.look_at = glm::dvec3(1.5, 0.8, 0.0);
  const RenderResult frustum = render(o);
  o.cull = false;
  const RenderResult all = render(o);
  const auto& j = frustum.summary;
  CHECK(j["fb_sha256"] == all.summary["fb_sha256"]);
  CHECK(all.summary["cull"]["chunks_sent"] == all.summary["cull"]["chunks"]);
  const uint64_t stream = j["cull"]["triangles_stream"], sent = j["cull"]["triangles_sent"];
  const uint64_t fr_culled = j["triangles_culled"]["frustum"], occ_culled = j["triangles_culled"]["occlusion"];
  CHECK(fr_culled > 0);
  CHECK(sent + fr_culled + occ_culled == stream);
  CHECK(j["triangles_in"].get<uint64_t>() == sent);
  CHECK(all.summary["triangles_in"].get<uint64_t>() == stream);
  CHECK(j["bus_bytes_saved"].get<uint64_t>() > 0);
}

TEST_CASE(".uts keeps the chunk bounds and refuses a table that lies", "[cull][uts][bad]") {
  const host::GridMesh gm = sphere_grid(100.0, 15.0);
  host::PreparedScene sc;
  sc.name = "sphere";
  sc.stream = host::encode(gm, host::EncodeOptions{});
  sc.uts = host::make_uts_params(100.0, 0.01, 32, 200.0, 1.0);
  const std::string path = "test_cull_bounds.uts";
  host::write_uts(sc, path);
  const host::PreparedScene back = host::read_uts(path);
  REQUIRE(back.stream.bounds.size() == sc.stream.bounds.size());
  for (std::size_t c = 0; c < sc.stream.bounds.size(); ++c) CHECK(back.stream.bounds[c] == sc.stream.bounds[c]);
  CHECK(back.stream.closed == sc.stream.closed);
  CHECK(back.stream.orientation == sc.stream.orientation);
  // A table that lies (chunk 0's box one grid unit too small), written with a valid checksum.
  host::PreparedScene liar = sc;
  liar.stream.bounds[0].hi[0] -= 1;
  host::write_uts(liar, path);
  try {
    host::read_uts(path);
    FAIL("a lying bounds table was accepted");
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("bounds do not match") != std::string::npos);
  }
  std::remove(path.c_str());
}
