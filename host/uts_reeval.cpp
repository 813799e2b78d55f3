#include "host/uts_reeval.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>

#include <glm/geometric.hpp>

#include "host/parallel.hpp"
#include "host/uts_grid.hpp"
#include "models/util/cpu_time.hpp"
#include "models/util/error.hpp"

namespace ptp::host {
namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point& t) {
  const Clock::time_point now = Clock::now();
  const double s = std::chrono::duration<double>(now - t).count();
  t = now;
  return s;
}


}  // namespace

Positions replay_refinement(const Mesh& input, const RefineTrace& tr, unsigned threads) {
  if (input.positions.size() != tr.input_vertices)
    throw Error("re-evaluation: the moved surface has " + std::to_string(input.positions.size()) +
                " vertices, the refinement was traced on " + std::to_string(tr.input_vertices));
  const std::size_t nin = tr.input_vertices, total = nin + tr.parents.size();
  Positions P(total);  // (the input copied, every traced vertex written)
  std::copy(input.positions.begin(), input.positions.end(), P.begin());
  std::vector<glm::dvec3> N;
  if (tr.normal_based) {
    N = vertex_normals(input);
    N.resize(total);
  }
  for (std::size_t p = 0; p + 1 < tr.pass_begin.size(); ++p) {
    const std::size_t b0 = tr.pass_begin[p], e0 = tr.pass_begin[p + 1];
    // the last pass's vertices are nobody's parents: their normals are never read
    const bool last = p + 2 == tr.pass_begin.size();
    parallel_for(e0 - b0, threads, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b0 + b; i < b0 + e; ++i) {
        const uint32_t a = tr.parents[i][0], c = tr.parents[i][1];
        const std::size_t v = nin + i;
        if (!tr.normal_based || (last && tr.flat[i])) {
          P[v] = 0.5 * (P[a] + P[c]);
        } else if (last) {
          P[v] = pn_edge_point(P[a], P[c], N[a], N[c]);
        } else if (tr.flat[i]) {  // as refine_to_edge_length: the midpoint, the normals' mean
          P[v] = 0.5 * (P[a] + P[c]);
          glm::dvec3 n = N[a] + N[c];
          const double l = glm::length(n);
          N[v] = l > 0 ? n / l : glm::dvec3(0.0);
        } else {
          pn_edge_midpoint(P[a], P[c], N[a], N[c], P[v], N[v]);
        }
      }
    });
  }
  return P;
}

DynamicScene::DynamicScene(const SceneOptions& opt, const CameraSpec& cam) : opt_(opt) {
  opt_.record = &rec_;
  base_ = prepare_scene(opt_, cam);
  opt_.record = nullptr;
  reevaluable_ = rec_.generated || rec_.refined;
  if (!reevaluable_) rec_ = DynamicRecord{};
}

std::size_t DynamicScene::record_bytes() const {
  return rec_.input.positions.size() * sizeof(glm::dvec3) + rec_.input.triangles.size() * 12 +
         rec_.trace.parents.size() * 9 + rec_.uts_triangles.size() * 12 + rec_.plan.bytes() + rec_.starts.bytes();
}

PreparedScene DynamicScene::frame(double phase, ReevalReport* report, unsigned threads, const FrameCull* cull) const {
  if (!std::isfinite(phase)) throw Error("deformation phase must be finite");
  const Clock::time_point t_start = Clock::now();
  Positions moved = rec_.input.positions;
  Deformation d = opt_.deform;
  d.phase = phase;
  deform_points(moved, rec_.wave_bounds, d);
  return evaluate(std::move(moved), &d, t_start, report, threads, cull);
}

PreparedScene DynamicScene::frame_positions(Positions input, ReevalReport* report,
                                            unsigned threads, const FrameCull* cull) const {
  const Clock::time_point t_start = Clock::now();
  if (input.size() != rec_.input.positions.size())
    throw Error(base_.name + ": a frame's vertex positions must be one per input vertex (" +
                std::to_string(rec_.input.positions.size()) + "), got " + std::to_string(input.size()));
  for (const glm::dvec3& p : input)
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw Error(base_.name + ": a frame's vertex position is not finite");
  return evaluate(std::move(input), nullptr, t_start, report, threads, cull);
}

PreparedScene DynamicScene::evaluate(Positions moved, const Deformation* wave,
                                     std::chrono::steady_clock::time_point t_start, ReevalReport* report,
                                     unsigned threads, const FrameCull* cull) const {
  if (!reevaluable_)
    throw Error(base_.name + ": the near-equilateral UTS (--uts-method grid) is not re-evaluated; it is prepared anew");
  ReevalReport rep;
  const double cpu0 = process_cpu_seconds();
  Clock::time_point t = Clock::now();
  rep.deform_seconds = std::chrono::duration<double>(t - t_start).count();
  // 1. the input, moved
  Mesh in;
  in.positions = std::move(moved);
  // 2. every UTS vertex from its parents
  Mesh m;
  if (rec_.generated) {
    m.positions = std::move(in.positions);
  } else {
    in.triangles = rec_.input.triangles;
    m.positions = replay_refinement(in, rec_.trace, threads);
  }
  rep.uts_vertices = m.positions.size();
  rep.vertex_seconds = since(t);
  // 3. eq. (1) on every edge
  const double l_max = base_.uts.l_max, l2 = l_max * l_max;
  const auto& T = rec_.uts_triangles;
  std::vector<char> bad(T.size(), 0);
  std::mutex merge;
  parallel_for(T.size(), threads, [&](std::size_t b, std::size_t e) {
    double lw = 0;
    std::size_t nb = 0;
    const glm::dvec3* P = m.positions.data();
    for (std::size_t i = b; i < e; ++i) {
      const glm::dvec3 &p0 = P[T[i][0]], &p1 = P[T[i][1]], &p2 = P[T[i][2]];
      const glm::dvec3 d01 = p0 - p1, d12 = p1 - p2, d20 = p2 - p0;
      const double tl = std::max(std::max(glm::dot(d01, d01), glm::dot(d12, d12)), glm::dot(d20, d20));
      if (tl > l2) {
        bad[i] = 1;
        ++nb;
      } else {
        lw = std::max(lw, tl);
      }
    }
    const std::lock_guard<std::mutex> lock(merge);
    rep.stretched_triangles += nb;
    rep.longest_edge = std::max(rep.longest_edge, lw);
  });
  rep.check_seconds = since(t);
  // 4. only what stretched: split locally (the children are written in their parents' places)
  SplitChildren split;
  Triangles& children = split.tri;
  if (rep.stretched_triangles) {
    for (std::size_t i = 0; i < T.size(); ++i)
      if (bad[i]) {
        m.triangles.push_back(T[i]);
        split.roots.push_back(uint32_t(i));
      }
    UtsBuildOptions bo;
    bo.refine = opt_.refine;
    bo.max_triangles = opt_.max_triangles;
    bo.threads = threads;
    split_long_edges_locally(m, l_max, bo, &split.end);
    children = std::move(m.triangles);
    if (split.end.size() != split.roots.size() || (!split.end.empty() && split.end.back() != children.size()))
      throw Error(base_.name + ": re-evaluation: the local split did not split every stretched triangle");
    rep.split_triangles = children.size();
    for (const auto& c : children)
      for (int k = 0; k < 3; ++k) {
        const glm::dvec3 dd = m.positions[c[k]] - m.positions[c[(k + 1) % 3]];
        rep.longest_edge = std::max(rep.longest_edge, glm::dot(dd, dd));
      }
  }
  rep.longest_edge = std::sqrt(rep.longest_edge);
  rep.split_seconds = since(t);
  // 5. quantise and encode along the same strips
  PreparedScene sc;
  sc.name = base_.name;
  sc.from_file = base_.from_file;
  sc.load = base_.load;
  sc.input_triangles = base_.input_triangles;
  sc.uts = base_.uts;
  sc.build = base_.build;
  sc.area = base_.area;
  if (rec_.generated && wave) {  // as prepare_scene: the bounds of the finely sampled analytic surface
    Mesh probe;
    probe.positions = rec_.probe;
    deform_points(probe.positions, rec_.wave_bounds, *wave);
    sc.bounds = bounds(probe);
  } else if (rec_.generated) {
    sc.bounds = bounds(m);
  } else {
    sc.bounds = bounds(in);
  }
  GridMesh gm = quantize_mesh(m, base_.uts.delta_l);  // m.triangles is empty here: vertices only
  sc.quant_max_error = gm.quant_max_error;
  sc.quant_rms_error = gm.quant_rms_error;
  rep.quantise_seconds = since(t);
  const int n_off = base_.stream.fmt.n_off;
  const std::vector<char>* skip = rep.stretched_triangles ? &bad : nullptr;
  const SplitChildren* in_place = children.empty() ? nullptr : &split;
  {  // two halves of the chunks, one per core, in the prepared stream's residual widths while the
     // histograms of this frame's steps are taken (again in the widths they choose if those differ);
     // the chunks the frame's camera culls are walked for their bounds only
    std::optional<ChunkCull> cc;
    if (cull && cull->cull) cc = cull->cull(sc.bounds, gm.xf, gm.radius, rec_.plan.closed, rec_.plan.orientation);
    ChunkFilter keep;
    if (cc) {
      keep.test = [&cc](const ChunkBounds& b) { return cc->test(b); };
      // the guess: the prepared frame's chunk bounds, moved into this frame's grid, under this camera
      const std::vector<ChunkBounds>& pb = base_.stream.bounds;
      if (pb.size() == rec_.plan.chunk_end.size()) {
        int32_t shift[3];
        for (int q = 0; q < 3; ++q)
          shift[q] = int32_t(std::lround((base_.stream.xf.origin[q] - gm.xf.origin[q]) / gm.xf.delta_l));
        keep.likely_sent.resize(pb.size());
        for (std::size_t c = 0; c < pb.size(); ++c) {
          ChunkBounds b = pb[c];
          for (int q = 0; q < 3; ++q) b.lo[q] += shift[q], b.hi[q] += shift[q];
          keep.likely_sent[c] = cc->test(b) == 0;
        }
      }
    }
    sc.stream = encode_plan_guessed(gm, rec_.plan, n_off, base_.stream.fmt, skip, threads, nullptr, in_place,
                                    &rep.format_reencoded, cc ? &keep : nullptr, &rec_.starts);
    rep.chunks_unencoded = sc.stream.dropped.total_chunks();
    rep.triangles_unencoded = sc.stream.dropped.total_triangles();
    rep.chunks_rewound = sc.stream.dropped.rewound;
    rep.chunks_walked_sent = sc.stream.dropped.walked_sent;
  }
  rep.encode_seconds = since(t);
  sc.uts_triangles = T.size() - rep.stretched_triangles + rep.split_triangles;
  sc.longest_edge = rep.longest_edge;
  rep.seconds = std::chrono::duration<double>(Clock::now() - t_start).count();
  rep.cpu_seconds = process_cpu_seconds() - cpu0;
  sc.prep_seconds = rep.seconds;
  if (cull && cull->whole && rep.chunks_unencoded)  // (not the frame's host work: after its clocks)
    sc.whole = std::make_shared<const EncodedStream>(
        encode_plan(gm, rec_.plan, sc.stream.fmt, skip, threads, nullptr, in_place, nullptr, nullptr, &rec_.starts));
  if (report) *report = rep;
  return sc;
}

}  // namespace ptp::host
