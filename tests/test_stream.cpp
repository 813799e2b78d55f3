// The host's data path: UTS refinement (eq. 1), quantisation (eqs. 16-18), the offset-encoded
// strips (eq. 2) and the .uts file.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>

#include <glm/geometric.hpp>

#include "host/default_scene.hpp"
#include "host/encode.hpp"
#include "host/scene.hpp"
#include "host/uts_file.hpp"
#include "models/util/error.hpp"
#include "test_util.hpp"
#include "icosahedron.hpp"
#include "fast_decoder_check.hpp"

using namespace ptp;
using Tri = std::array<std::array<int32_t, 3>, 3>;

namespace {
// A triangle up to rotation of its vertex order (winding kept).
Tri canonical(const Tri& t) {
  Tri best = t;
  for (int m = 1; m < 3; ++m) {
    const Tri r{t[m], t[(m + 1) % 3], t[(m + 2) % 3]};
    if (r < best) best = r;  // the smallest rotation (well defined with repeated vertices too)
  }
  return best;
}

void check_round_trip(const host::GridMesh& gm, const host::EncodedStream& es) {
  std::vector<Tri> want, got;
  want.reserve(gm.tri.size());
  for (const auto& t : gm.tri) want.push_back(canonical({gm.v[t[0]], gm.v[t[1]], gm.v[t[2]]}));
  for (const Tri& t : host::decode_triangles(es.view())) got.push_back(canonical(t));
  std::sort(want.begin(), want.end());
  std::sort(got.begin(), got.end());
  REQUIRE(got.size() == want.size());
  std::size_t diff = 0, first = got.size();
  for (std::size_t i = 0; i < got.size(); ++i)
    if (got[i] != want[i]) {
      ++diff;
      if (first == got.size()) first = i;
    }
  if (diff) {
    const Tri& g = got[first];
    const Tri& w = want[first];
    INFO("first difference: decoded (" << g[0][0] << "," << g[0][1] << "," << g[0][2] << ")(" << g[1][0] << ","
         << g[1][1] << "," << g[1][2] << ")(" << g[2][0] << "," << g[2][1] << "," << g[2][2] << ") vs mesh ("
         << w[0][0] << "," << w[0][1] << "," << w[0][2] << ")(" << w[1][0] << "," << w[1][1] << "," << w[1][2]
         << ")(" << w[2][0] << "," << w[2][1] << "," << w[2][2] << ")");
    CHECK(diff == 0);
  }
  REQUIRE_NOTHROW(host::validate_stream(es.view(), es.stats.strips, es.stats.triangles));
  CHECK(test::check_fast_decoder(es.view()) == es.stats.triangles);  // the fast model's decoder too
}

// Prepares a mesh as a UTS for a small camera (so the suite stays fast) and checks everything.
struct Prepared {
  host::GridMesh gm;
  host::EncodedStream es;
  double l_max = 0;
};
Prepared prepare_small(const std::string& path, int width) {
  host::CameraSpec cam;
  cam.width = width;
  cam.height = width * 3 / 4;
  host::Mesh m = host::load_mesh(path);
  const host::Bounds b = host::bounds(m);
  const glm::dvec3 e = b.extent();
  const double size = std::max(e.x, std::max(e.y, e.z));
  const host::UtsParams u =
      host::make_uts_params(host::dmin_eq15(size, cam), host::pixel_gamma(cam), 32, size, host::surface_area(m));
  host::refine_to_edge_length(m, u.l_max, 20000000, host::RefineOptions{true, 60.0});
  Prepared p;
  p.gm = host::quantize_mesh(m, u.delta_l);
  p.es = host::encode(p.gm, 6);
  p.l_max = u.l_max;
  return p;
}

// Longest edge of the decoded triangles, grid units.
double longest_decoded_edge(const host::EncodedStream& es) {
  double worst = 0;
  for (const Tri& t : host::decode_triangles(es.view()))
    for (int k = 0; k < 3; ++k) {
      double d2 = 0;
      for (int q = 0; q < 3; ++q) {
        const double d = double(t[k][q]) - t[(k + 1) % 3][q];
        d2 += d * d;
      }
      worst = std::max(worst, d2);
    }
  return std::sqrt(worst);
}

std::string decompressed(const std::string& gz) {
  const std::string out = "ptp_test_" + gz.substr(gz.find_last_of('/') + 1, gz.size() - gz.find_last_of('/') - 4);
  const std::string cmd = "gzip -dc '" + gz + "' > '" + out + "'";
  REQUIRE(std::system(cmd.c_str()) == 0);
  return out;
}
}  // namespace

TEST_CASE("eqs. (16), (18): bit widths, the paper's limiting case", "[stream][eq16]") {
  // theta = 45 deg spread over 800 pixels (PAPER.md, Table 2 notes), surface filling the screen
  // at D_min (eq. 15), M = 32: n_vertex = log2(l / dl) = log2(M tan(theta/2) / tan(gamma/2))
  host::CameraSpec cam;
  cam.width = 800;
  cam.height = 800;  // square: theta = fov = 45 deg
  cam.fov_deg = 45;
  const double gamma = host::pixel_gamma(cam);
  CHECK(gamma == Approx(2 * std::atan(std::tan(M_PI / 8) / 800)));
  const double l = 1.8;
  const double d_min = host::dmin_eq15(l, cam);
  CHECK(d_min == Approx(1.8 / (2 * std::tan(M_PI / 8))));
  const host::UtsParams u = host::make_uts_params(d_min, gamma, 32, l, 1.0);
  CHECK(u.l_max == Approx(2 * d_min * std::tan(gamma / 2)));
  CHECK(u.delta_l == Approx(u.l_max / 32));
  // l / dl = 32 * 800 / 2 * ... = 32 * 400 exactly when tan(gamma/2) = tan(theta/2)/800
  CHECK(u.n_vertex == Approx(std::log2(32.0 * 800.0)).epsilon(1e-9));
  CHECK(std::ceil(u.n_vertex) == 15);  // the paper's n_vertex = 15
  CHECK(u.n_offset == Approx(5.0));     // the paper's n_offset = log2 M = 5
  // eq. (19): equilateral triangles of side L_max
  CHECK(u.n_t_estimate == Approx(1.0 / (std::sqrt(3.0) / 4 * u.l_max * u.l_max)));
}

TEST_CASE("the SMPL-X human at D_min = 2 m: eq. (19) near the paper's 1.1e6", "[stream][eq19]") {
  host::CameraSpec cam;
  cam.width = 800;
  cam.height = 600;
  const host::Mesh m = host::load_mesh(test::shared_mesh("human_smplx_neutral.obj"));
  // the paper's gamma: theta / 800 with theta = 45 deg
  const double gamma_paper = (M_PI / 4) / 800;
  const host::UtsParams u = host::make_uts_params(2.0, gamma_paper, 32, 1.72, host::surface_area(m));
  CHECK(u.n_t_estimate == Approx(1.1e6).epsilon(0.02));
  // ours, one central pixel's angle 2 atan(tan(22.5 deg) / 800), is 5.5 % larger: N_T scales
  // with 1 / gamma^2
  const host::UtsParams v = host::make_uts_params(2.0, host::pixel_gamma(cam), 32, 1.72, host::surface_area(m));
  const double ratio = gamma_paper / host::pixel_gamma(cam);
  CHECK(v.n_t_estimate == Approx(u.n_t_estimate * ratio * ratio).epsilon(1e-6));
}

TEST_CASE("encoder and decoder: a hand-made strip", "[stream]") {
  // A 2 x 2 quad grid: 8 triangles, consistently wound; one strip with offsets of +-1.
  host::GridMesh gm;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) gm.v.push_back({i, j, 0});
  auto id = [](int i, int j) { return uint32_t(j * 3 + i); };
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      gm.tri.push_back({id(i, j), id(i + 1, j), id(i, j + 1)});
      gm.tri.push_back({id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  const host::EncodedStream es = host::encode(gm, 3);
  CHECK(es.fmt.n_v == 2);  // span 2 needs 2 bits
  CHECK(es.stats.triangles == 8);
  CHECK(es.stats.restarts_offset == 0);
  check_round_trip(gm, es);
  // The grid is an affine image of the regular triangular lattice: the parallelogram over every
  // edge is the neighbour's vertex exactly, so every residual is 0, one bit wide, class 0.
  CHECK(es.fmt.res_w[0] == 1);
  CHECK(es.stats.class_steps[0] == es.stats.steps);
  // bits: per strip a short header 1 + 5 + 2 and a compact start 3*2 + 6*3 (32), or an attached
  // start: the header, 6 + 2 + 2 and a class-0 residual 1 + 3*1 (22); per step swap 1 + class code
  // 1 + 3 * 1 = 5
  const uint64_t att = es.stats.attached_starts;
  CHECK(es.stats.bits == (es.stats.strips - att) * 32 + att * 22 + (8 - es.stats.strips) * 5);
  // 2-bit offsets cannot hold +-1 and +1 ... they can ([-2, 1]); 2 bits for the offsets of a
  // grid with steps of 2 force restarts
  host::GridMesh wide = gm;
  for (auto& v : wide.v)
    for (int q = 0; q < 3; ++q) v[q] *= 2;
  const host::EncodedStream es2 = host::encode(wide, 2);
  CHECK(es2.stats.restarts_offset + es2.stats.long_starts > 0);
  check_round_trip(wide, es2);
}

TEST_CASE("residual widths: the least-bits classes for a histogram", "[stream]") {
  // 100 steps of 1-bit residuals and 10 of 5 bits: {1, 5, 5, 5} costs 100 * (1 + 1 + 3) + 10 *
  // (1 + 2 + 15) = 680 bits; any other choice sends the 5-bit ones in a longer class code (19 bits
  // each) or the 1-bit ones wider.
  uint64_t hist[dp::N_RES_MAX + 2] = {};
  hist[1] = 100;
  hist[5] = 10;
  dp::StreamFormat f;
  host::choose_residual_widths(hist, f);
  CHECK(f.res_w[0] == 1);
  CHECK(f.res_w[1] == 5);
  CHECK(f.res_w[2] == 5);
  CHECK(f.res_w[3] == 5);
  // one width only: all four classes hold it
  uint64_t one[dp::N_RES_MAX + 2] = {};
  one[4] = 7;
  host::choose_residual_widths(one, f);
  CHECK((f.res_w[0] == 4 && f.res_w[3] == 4));
  CHECK(f.reuse_code == dp::CODE_WORDS - 1);
  // The code words follow the counts, not the widths: 100 steps of 5 bits and 10 of 1 bit cost
  // 100 * (1 + 1 + 15) + 10 * (1 + 2 + 3) = 1760 bits with the 5-bit class on word 0 and the
  // 1-bit one on word 10, against 10 * (1 + 1 + 3) + 100 * (1 + 2 + 15) = 1850 the other way.
  uint64_t wide[dp::N_RES_MAX + 2] = {};
  wide[1] = 10;
  wide[5] = 100;
  host::choose_residual_widths(wide, f);
  CHECK(f.res_w[0] == 5);
  CHECK(f.res_w[1] == 1);
  CHECK(f.reuse_code == dp::CODE_WORDS - 1);  // no reuse: it keeps the last word
  CHECK(dp::vcode_bits(f, 0) == 16);
  CHECK(dp::vcode_bits(f, 1) == 5);
  // When the 5-bit steps can all reuse a history vertex, the reuse takes word 0 (1 + 8 bits
  // instead of 1 + 2 + 15) and the 1-bit class word 10.
  uint64_t reusable[dp::N_RES_MAX + 2] = {};
  reusable[5] = 100;
  host::choose_residual_widths(wide, reusable, f);
  CHECK(f.reuse_code == 0);
  CHECK(dp::class_code_bits(f, dp::VCODE_REUSE) == 1);
  CHECK(f.res_w[0] == 1);
  CHECK(dp::class_code_bits(f, 0) == 2);
  CHECK(dp::residual_widths_valid(f));
}

TEST_CASE("stream format: the reuse's code word and the classes' words", "[stream]") {
  dp::StreamFormat f;
  for (int p = 0; p < dp::CODE_WORDS; ++p) {
    f.reuse_code = p;
    // every word stands for one symbol and back
    for (int i = 0; i < dp::CODE_WORDS; ++i) CHECK(dp::symbol_code_word(f, dp::code_word_symbol(f, i)) == i);
    CHECK(dp::code_word_symbol(f, p) == dp::VCODE_REUSE);
    // the words as read: i ones then a zero (i < 4), or four ones
    for (int i = 0; i < dp::CODE_WORDS; ++i) {
      const uint64_t bits = (uint64_t(1) << (i < 4 ? i : 4)) - 1;
      CHECK(dp::code_word(bits) == i);
      CHECK(dp::code_word(bits | uint64_t(0xf0)) == i);  // the bits after the word do not matter
    }
  }
  f.reuse_code = dp::CODE_WORDS;
  CHECK_FALSE(dp::residual_widths_valid(f));
}

TEST_CASE("a residual wider than the format's widest class restarts its strip", "[stream]") {
  // A strip over a bent grid of step 8 whose residuals need 5 bits, encoded in a format whose
  // widest class holds 3: every such step becomes a new strip start, and the round trip holds.
  host::GridMesh gm;
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) gm.v.push_back({8 * i, 8 * j, (i * i + j) % 3 == 0 ? 9 : 0});
  auto id = [](int i, int j) { return uint32_t(j * 4 + i); };
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) {
      gm.tri.push_back({id(i, j), id(i + 1, j), id(i, j + 1)});
      gm.tri.push_back({id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  host::EncodeOptions o;
  o.n_off = 6;
  o.cone_deg = 180.0;  // one chunk: the bends would end every strip at a 15-degree cone
  const host::EncodedStream free_es = host::encode(gm, o);
  check_round_trip(gm, free_es);
  CHECK(free_es.stats.restarts_offset == 0);
  CHECK(free_es.stats.steps > 0);
  CHECK(free_es.fmt.res_w[3] >= 5);
  dp::StreamFormat narrow = free_es.fmt;
  for (int k = 0; k < dp::RES_CLASSES; ++k) narrow.res_w[k] = std::min(narrow.res_w[k], 3);
  o.format = &narrow;
  const host::EncodedStream es = host::encode(gm, o);
  CHECK(es.fmt.res_w[3] == 3);
  CHECK(es.stats.restarts_offset > 0);
  CHECK(es.stats.strips == free_es.stats.strips + es.stats.restarts_offset);
  check_round_trip(gm, es);
}

TEST_CASE("round trip on the default scene; eq. (1) holds with the quantisation slack", "[stream]") {
  host::CameraSpec cam;
  cam.width = 256;
  cam.height = 192;
  const host::DefaultScene probe = host::make_default_scene(0.02);
  const glm::dvec3 e = host::bounds(probe.mesh).extent();
  const double size = std::max(e.x, std::max(e.y, e.z));
  const host::UtsParams u =
      host::make_uts_params(host::dmin_eq15(size, cam), host::pixel_gamma(cam), 32, size, host::surface_area(probe.mesh));
  const host::DefaultScene ds = host::make_default_scene(u.l_max);
  CHECK(ds.longest_edge <= u.l_max);
  const host::GridMesh gm = host::quantize_mesh(ds.mesh, u.delta_l);
  const host::EncodedStream es = host::encode(gm, 6);
  check_round_trip(gm, es);
  CHECK(es.stats.restarts_offset == 0);
  // Chunks for culling end strips at patch boundaries: measured 23.7 bits at this small view
  // before the parallelogram residuals (20-bit steps), XX now. Without chunking (one patch of
  // everything) the starts weigh less.
  CHECK(es.stats.bits_per_triangle() < 25.0);
  host::EncodeOptions whole;
  whole.chunk_triangles = 1u << 24;
  whole.cone_deg = 180.0;
  const host::EncodedStream es1 = host::encode(gm, whole);
  check_round_trip(gm, es1);
  CHECK(es1.chunks.size() == 1);
  CHECK(es1.stats.bits_per_triangle() < 21.0);
  // every decoded edge <= L_max + sqrt(3) dl (each vertex moves <= sqrt(3)/2 dl)
  const double slack = (32.0 + std::sqrt(3.0)) * (32.0 + std::sqrt(3.0));
  CHECK(longest_decoded_edge(es) * longest_decoded_edge(es) <= slack);
}

TEST_CASE("round trip on every shared mesh", "[stream][mesh]") {
  const char* files[] = {"stanford_bunny.obj", "stanford_dragon_res3.obj", "stanford_xyzrgb_dragon_100k.ply",
                         "stanford_happy_buddha_100k.obj", "human_smplx_neutral.obj", "human_smpl_male.obj",
                         "airplane_yahoojapan.obj", "sibenik.ply", "spot_23k.obj", "utah_teapot.obj",
                         "sponza_dabrovic.obj.gz", "conference.ply.gz"};
  for (const char* f : files) {
    std::string path = test::shared_mesh(f);
    const bool gz = path.size() > 3 && path.substr(path.size() - 3) == ".gz";
    if (gz) path = decompressed(path);
    INFO(f);
    const Prepared p = prepare_small(path, 64);
    check_round_trip(p.gm, p.es);
    // eq. (1) on the decoded triangles, in grid units: L_max = 32 dl, plus sqrt(3) dl slack
    CHECK(longest_decoded_edge(p.es) <= 32.0 + std::sqrt(3.0));
    std::printf("%-34s UTS %9llu triangles, %6llu strips (mean %.1f), %.2f bits/triangle, restarts %llu\n", f,
                (unsigned long long)p.es.stats.triangles, (unsigned long long)p.es.stats.strips,
                p.es.stats.mean_strip_triangles(), p.es.stats.bits_per_triangle(),
                (unsigned long long)p.es.stats.restarts_offset);
    if (gz) std::remove(path.c_str());
  }
}

TEST_CASE("normal-based refinement approaches the smooth surface", "[stream][refine]") {
  // An icosahedron refined flat to edges <= 0.7 of 2 (480 faces) and pushed onto the unit sphere
  // (neighbouring normals ~15 deg apart): its vertex normals are the sphere's. PN edge curves put split vertices near the
  // sphere; flat midpoints stay on the facets.
  host::Mesh ico = test::icosahedron();
  host::refine_to_edge_length(ico, 0.7, 100000, host::RefineOptions{false, 60.0});  // edges 2 -> 0.5
  for (auto& p : ico.positions) p = glm::normalize(p);
  auto worst_radius_error = [&](bool pn) {
    host::Mesh m = ico;
    host::refine_to_edge_length(m, 0.05, 1000000, host::RefineOptions{pn, 60.0});
    double w = 0;
    for (const auto& p : m.positions) w = std::max(w, std::fabs(glm::length(p) - 1.0));
    return w;
  };
  const double flat = worst_radius_error(false), pn = worst_radius_error(true);
  std::printf("icosphere (480 faces) -> sphere, max radial error: flat %.5f, PN %.5f\n", flat, pn);
  CHECK(flat > 0.01);  // a facet's centre sits well inside the sphere (measured 0.0168)
  CHECK(pn < 0.25 * flat);  // measured 0.0031: the cubic edge curves follow the sphere
  // creases stay sharp: every dihedral angle of an octahedron (109.5 deg between faces, 70.5 deg
  // between their normals) exceeds the 60 deg crease angle, so nothing curves
  host::Mesh oct;
  oct.positions = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  oct.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  host::refine_to_edge_length(oct, 0.1, 1000000, host::RefineOptions{true, 60.0});
  double w = 0;
  for (const auto& p : oct.positions) w = std::max(w, std::fabs(std::fabs(p.x) + std::fabs(p.y) + std::fabs(p.z) - 1.0));
  CHECK(w < 1e-12);  // every vertex still on the octahedron's faces
}

TEST_CASE(".uts file: write, read, and the same render", "[stream][uts]") {
  host::SceneOptions so;
  host::CameraSpec cam;
  cam.width = 128;
  cam.height = 96;
  const host::PreparedScene sc = host::prepare_scene(so, cam);
  const std::string path = "ptp_test_scene.uts";
  host::write_uts(sc, path);
  const host::PreparedScene back = host::read_uts(path);
  CHECK(back.stream.words == sc.stream.words);
  CHECK(back.stream.stats.triangles == sc.stream.stats.triangles);
  CHECK(back.stream.stats.strips == sc.stream.stats.strips);
  CHECK(back.stream.fmt.n_v == sc.stream.fmt.n_v);
  CHECK(back.uts.d_min == sc.uts.d_min);
  CHECK(back.stream.xf.delta_l == sc.stream.xf.delta_l);
  CHECK(back.bounds.lo == sc.bounds.lo);
  std::remove(path.c_str());
}

TEST_CASE(".uts file: corrupt, truncated, wrong version, lying counts", "[stream][uts][bad]") {
  host::SceneOptions so;
  host::CameraSpec cam;
  cam.width = 64;
  cam.height = 48;
  const host::PreparedScene sc = host::prepare_scene(so, cam);
  const std::string good = "ptp_test_good.uts", bad = "ptp_test_bad.uts";
  host::write_uts(sc, good);
  std::vector<char> bytes;
  {
    std::ifstream in(good, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  auto write_bad = [&](const std::vector<char>& b) {
    std::ofstream out(bad, std::ios::binary | std::ios::trunc);
    out.write(b.data(), std::streamsize(b.size()));
  };
  auto expect_error = [&](const std::vector<char>& b, const std::string& what) {
    write_bad(b);
    try {
      host::read_uts(bad);
      FAIL("no error for " << what);
    } catch (const Error& e) {
      INFO(what << ": " << e.what());
      CHECK(std::string(e.what()).find(bad) != std::string::npos);
    }
  };
  // a bit flip anywhere in the payload, the header, or the checksum itself
  for (std::size_t at : {std::size_t(100), bytes.size() / 2, bytes.size() - 40, bytes.size() - 1}) {
    auto b = bytes;
    b[at] ^= 0x10;
    expect_error(b, "bit flip at " + std::to_string(at));
  }
  // truncation
  for (std::size_t len : {std::size_t(0), std::size_t(5), std::size_t(200), bytes.size() / 2, bytes.size() - 1}) {
    expect_error(std::vector<char>(bytes.begin(), bytes.begin() + long(len)), "truncated to " + std::to_string(len));
  }
  // wrong version; an older one (version 2: 20-bit steps of offsets from a shared vertex) is
  // refused with the advice to prepare again
  {
    auto b = bytes;
    b[8] = 7;
    expect_error(b, "version 7");
    b[8] = 2;
    write_bad(b);
    try {
      host::read_uts(bad);
      FAIL("version 2 accepted");
    } catch (const Error& e) {
      CHECK(std::string(e.what()).find("re-run ptp prepare") != std::string::npos);
    }
  }
  // a residual width past N_RES_MAX or a reuse code word past the fifth (with a valid checksum):
  // refused by name
  for (int field = 0; field < 3; ++field) {
    host::PreparedScene liar = sc;
    if (field == 0) liar.stream.fmt.res_w[0] = dp::N_RES_MAX + 1;
    if (field == 1) liar.stream.fmt.res_w[2] = 0;
    if (field == 2) liar.stream.fmt.reuse_code = dp::CODE_WORDS;
    host::write_uts(liar, bad);
    try {
      host::read_uts(bad);
      FAIL("an out-of-range stream format accepted (field " << field << ")");
    } catch (const Error& e) {
      CHECK(std::string(e.what()).find("residual widths or reuse code out of range") != std::string::npos);
    }
  }
  // not a .uts at all
  expect_error(std::vector<char>(1000, 'x'), "random bytes");
  // lying counts with a valid checksum: the triangle count in the header is off by one. The
  // reader recomputes nothing but the hash, so forge the hash too: the stream check must catch it.
  {
    host::PreparedScene liar = sc;
    liar.stream.stats.triangles += 1;
    host::write_uts(liar, bad);
    CHECK_THROWS_AS(host::read_uts(bad), Error);
    host::PreparedScene liar2 = sc;
    liar2.stream.chunks.back().strips += 1;
    host::write_uts(liar2, bad);
    CHECK_THROWS_AS(host::read_uts(bad), Error);
  }
  CHECK_THROWS_AS(host::read_uts("/nonexistent/file.uts"), Error);
  std::remove(good.c_str());
  std::remove(bad.c_str());
}

TEST_CASE("the UTS dump (--dump-uts) holds the exact rendered triangles", "[stream][dump]") {
  host::SceneOptions so;
  host::CameraSpec cam;
  cam.width = 64;
  cam.height = 48;
  const host::PreparedScene sc = host::prepare_scene(so, cam);
  const std::string path = "ptp_test_dump.ply";
  host::dump_uts_ply(sc.stream.view(), sc.stream.xf, path);
  const host::Mesh m = host::load_mesh(path);  // read back through OpenMesh (float precision)
  CHECK(m.triangles.size() == sc.stream.stats.triangles);
  const auto tris = host::decode_triangles(sc.stream.view());
  // the world position of the first decoded vertex is in the file (to float precision)
  const glm::dvec3 w = host::grid_to_world(sc.stream.xf, tris[0][0].data());
  double best = 1e9;
  for (const auto& p : m.positions) best = std::min(best, glm::length(p - w));
  CHECK(best < 1e-6);
  std::remove(path.c_str());
}

TEST_CASE("quantize_mesh rounds every coordinate to the nearest grid point, ties to even (std::nearbyint)", "[stream]") {
  // Vertices at exact half steps (the ties), just beside them, at negative zero and far out, about
  // an origin the bounds put at 0: each grid coordinate must be std::nearbyint of position / delta_l.
  host::Mesh m;
  const double dl = 0.5;
  const double xs[] = {0.0, -0.0, 0.25, -0.25, 0.75, -0.75, 1.25, -1.25, 0.2500000000000001, 0.7499999999999999,
                       1234567.25, -1234567.25, 2097151.75, -2097151.75, 3.3, -3.3, 0.1, -0.1};
  for (double x : xs) m.positions.push_back({x, -x, 0.5 * x});
  m.positions.push_back({2097152.0, -2097152.0, 0.0});  // the bounds symmetric about 0
  m.positions.push_back({-2097152.0, 2097152.0, 0.0});
  const host::GridMesh gm = host::quantize_mesh(m, dl);
  REQUIRE(gm.xf.origin == glm::dvec3(0.0));
  for (std::size_t i = 0; i < m.positions.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      INFO("vertex " << i << " coordinate " << c << ": " << m.positions[i][c]);
      CHECK(gm.v[i][c] == int32_t(std::nearbyint(m.positions[i][c] / dl)));
    }
  CHECK(gm.v[2][0] == 0);   // 0.5: a tie, to even
  CHECK(gm.v[4][0] == 2);   // 1.5
  CHECK(gm.v[6][0] == 2);   // 2.5
  CHECK(gm.v[7][0] == -2);  // -2.5
}
