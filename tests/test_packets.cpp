// Input packets (models/cycle/input_port.hpp): the cycle model's and the IP's packet framing of
// a stream. Its own file because the packets are SystemC channel beats (hw/modules/channels.hpp),
// and tests/test_stream.cpp is also in ptp_tests_core, the sanitizer stage's SystemC-free suite.
#include <catch2/catch.hpp>

#include <cstdint>
#include <vector>

#include "host/camera.hpp"
#include "host/scene.hpp"
#include "models/cycle/input_port.hpp"

using namespace ptp;

namespace {
// The generated default scene at 64 x 48: a few dozen chunks, one stream walk in milliseconds.
host::PreparedScene small_default_scene() {
  host::SceneOptions so;
  host::CameraSpec cam;
  cam.width = 64;
  cam.height = 48;
  return host::prepare_scene(so, cam);
}
}  // namespace

TEST_CASE("input packets merge runs of consecutive chunks, never across a culled gap", "[stream][packets]") {
  const host::PreparedScene sc = small_default_scene();
  const dp::StreamView v = sc.stream.view();
  REQUIRE(v.n_chunks > 20);
  auto descriptors = [](const std::vector<hw::StreamBeat>& p, uint64_t* strips) {
    uint64_t n = 0;
    *strips = 0;
    for (std::size_t i = 0; i < p.size();) {
      if ((p[i].w0 & 3u) == hw::PKT_END) break;
      ++n;
      *strips += p[i].w0 >> 8;
      i += 1 + std::size_t(p[i].w1);
    }
    return n;
  };
  uint64_t strips_one = 0, strips_merged = 0;
  const auto one = cycle::make_packets(v, 1);
  const auto merged = cycle::make_packets(v);
  CHECK(descriptors(one, &strips_one) == v.n_chunks);
  const uint64_t packets = descriptors(merged, &strips_merged);
  // the whole stream is contiguous: packets of at most 4096 triangles, greedily filled
  uint64_t tris = 0;
  for (uint64_t c = 0; c < v.n_chunks; ++c) tris += v.chunks[c].triangles;
  CHECK(packets >= (tris + cycle::PACKET_TRIANGLES - 1) / cycle::PACKET_TRIANGLES);
  CHECK(packets < v.n_chunks / 4);
  CHECK(strips_one == sc.stream.stats.strips);
  CHECK(strips_merged == sc.stream.stats.strips);
  CHECK(merged.size() < one.size());
  // every other chunk (as culling leaves them): no two listed chunks are adjacent, no merging
  std::vector<dp::ChunkEntry> odd;
  for (uint64_t c = 1; c < v.n_chunks; c += 2) odd.push_back(v.chunks[c]);
  dp::StreamView part = v;
  part.chunks = odd.data();
  part.n_chunks = odd.size();
  uint64_t strips_part = 0;
  CHECK(descriptors(cycle::make_packets(part), &strips_part) == odd.size());
}

TEST_CASE("input packets from the encoder's chunk lengths equal those found by walking the chunks", "[stream][packets]") {
  // ptp prepare's summary passes each chunk's end bit (ChunkBounds::bits) instead of decoding the
  // stream a second time; the packets must be the same beats.
  const host::PreparedScene sc = small_default_scene();
  const dp::StreamView v = sc.stream.view();
  REQUIRE(v.n_chunks >= 32);  // stream_bit_counts below walks the table in two runs
  REQUIRE(sc.stream.bounds.size() == v.n_chunks);
  std::vector<uint64_t> ends;
  for (uint64_t c = 0; c < v.n_chunks; ++c) {
    ends.push_back(v.chunks[c].bit + sc.stream.bounds[c].bits);
    REQUIRE(ends.back() == cycle::chunk_end_bit(v, c));
  }
  for (uint64_t max_tris : {uint64_t(1), uint64_t(300), cycle::PACKET_TRIANGLES})
    CHECK(cycle::make_packets(v, max_tris, ends.data()) == cycle::make_packets(v, max_tris));
  // the bit counts (the chunks on two cores) add up to the stream's own totals
  const host::StreamBitCounts n = host::stream_bit_counts(v);
  uint64_t bits = n.strip_header + n.first_vertex + n.start_rest + n.attached + n.swap + n.class_code + n.reuse, steps = n.reuse_steps;
  for (int k = 0; k < dp::RES_CLASSES; ++k) {
    bits += n.residual[k];
    steps += n.steps[k];
  }
  CHECK(bits == sc.stream.stats.bits);
  CHECK(n.swap == steps);
  CHECK(steps + sc.stream.stats.strips == sc.stream.stats.triangles);
  CHECK(n.attached_starts == sc.stream.stats.attached_starts);
}
