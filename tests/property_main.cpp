// ptp_property: the fixed-vs-double property test at any length, in batches with their own seeds
// so that a bad batch can be replayed alone:
//   ptp_property --triangles 100000000 --seed 1 [--per-camera 1000]
//   ptp_property --replay SEED [--per-camera 1000]     (one batch of 1000 cameras)
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "property.hpp"

int main(int argc, char** argv) {
  uint64_t triangles = 1000000, seed = 1, per_camera = 1000;
  bool replay = false;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    const uint64_t v = std::strtoull(argv[i + 1], nullptr, 10);
    if (k == "--triangles") triangles = v;
    else if (k == "--seed") seed = v;
    else if (k == "--per-camera") per_camera = v;
    else if (k == "--replay") { seed = v; replay = true; }
    else { std::fprintf(stderr, "ptp_property: unknown option %s\n", k.c_str()); return 2; }
  }
  if (per_camera == 0 || per_camera > 1000000) { std::fprintf(stderr, "ptp_property: bad --per-camera\n"); return 2; }
  const int cameras = 1000;
  const uint64_t per_batch = uint64_t(cameras) * per_camera;
  const uint64_t batches = replay ? 1 : (triangles + per_batch - 1) / per_batch;
  uint64_t tri = 0, dis = 0, writes = 0, t_off = 0, worst_dis_seed = seed, worst_dist_seed = seed;
  double worst_rate = -1, worst_dist = -1, max_t_rel = 0;
  for (uint64_t b = 0; b < batches; ++b) {
    const uint64_t s = seed + b;
    const ptp::test::Agreement ag = ptp::test::run_trials(s, cameras, int(per_camera));
    tri += ag.triangles;
    dis += ag.disagree;
    writes += ag.writes;
    t_off += ag.t_off;
    max_t_rel = std::max(max_t_rel, ag.max_t_rel);
    const double rate = double(ag.disagree) / double(ag.triangles);
    if (rate > worst_rate) { worst_rate = rate; worst_dis_seed = s; }
    if (ag.max_dist_err > worst_dist) { worst_dist = ag.max_dist_err; worst_dist_seed = s; }
    if ((b + 1) % 10 == 0 || b + 1 == batches)
      std::fprintf(stderr, "batch %llu/%llu: %llu triangles, disagreement %.4g %%\n", (unsigned long long)(b + 1),
                   (unsigned long long)batches, (unsigned long long)tri, 100.0 * double(dis) / double(tri));
  }
  std::printf("triangles %llu\ndisagree %llu\nrate %.6g\nwrites %llu\nt_off_1e-5 %llu\nmax_t_rel %.6g\n"
              "worst_batch_rate %.6g (replay: --replay %llu --per-camera %llu)\n"
              "worst_distance_error_l_max %.6g (replay: --replay %llu --per-camera %llu)\n",
              (unsigned long long)tri, (unsigned long long)dis, double(dis) / double(tri), (unsigned long long)writes,
              (unsigned long long)t_off, max_t_rel, worst_rate, (unsigned long long)worst_dis_seed,
              (unsigned long long)per_camera, worst_dist, (unsigned long long)worst_dist_seed,
              (unsigned long long)per_camera);
  return 0;
}
