#include "models/cost/opcost.hpp"

#include "models/util/error.hpp"

namespace ptp::cost {

const char* stage_name(int s) {
  static const char* names[N_STAGES] = {"1 vertex (l, d_z, d_y)", "2 splitter", "3 index (N_z, N_y)",
                                        "3 t", "3 normal", "4 fact (eqs. 7, 8)", "5 write"};
  return s >= 0 && s < N_STAGES ? names[s] : "?";
}

Ops FrameOps::total() const {
  Ops t;
  for (const Ops& o : stage) t += o;
  return t;
}

FrameOps frame_ops(const dp::Counters& c, int k_max, bool coverage_exact) {
  // The events, from the call structure of dp::process_triangle_uncounted / split_triangle /
  // emit_triangle:
  //   every triangle: entry (l_vm, near cull); not culled: split_measure + split_depth;
  //   k = 0: eq. (7) once; if it holds, face_cross; if not degenerate, (exact mode: three
  //          vertex_frac,) emit (ray_of, address ...);
  //   k > 0: face_cross; if not degenerate, cover_fits64 and V(k) grid vertices (child_vertex,
  //          the unrounded grid point, ray_index; exact mode: vertex_frac) and 4^k children, each
  //          eq. (7) and, if it holds, ray_of + address;
  //   on screen: exact mode: the claim (span_one + covers_exact; rejected: exact_rejected);
  //   a hit: nearest vertex, t, the write; the triangle's first write: normal_code.
  if (c.culled_near > c.triangles_in || c.split_vertices > c.vertices_stage1 ||
      c.culled_degenerate_split > c.culled_degenerate ||
      c.culled_near + c.triangles_split + c.culled_degenerate_split > c.triangles_in ||
      (c.triangles_split > 0 && c.split_vertices == 0) ||
      c.hits + c.off_screen + c.exact_rejected > c.unsplit_fact_passes + c.split_children ||
      (c.hits > 0 && c.normals_coded == 0) || (c.exact_rejected > 0 && !coverage_exact))
    throw Error("operation counts: the counters are not those of one fast-model frame "
                "(the cycle model does not keep the events the counts need)");
  FrameOps f;
  f.strip_vertices = c.vertices_stage1 - c.split_vertices;
  f.triangles = c.triangles_in;
  f.decided = c.triangles_in - c.culled_near;
  const uint64_t unsplit = f.decided - c.triangles_split - c.culled_degenerate_split;
  f.fact_tests = unsplit + c.split_children;
  f.cross_products = c.unsplit_fact_passes + c.triangles_split + c.culled_degenerate_split;
  f.split_vertices = c.split_vertices;
  f.fact_passes = c.hits + c.off_screen + c.exact_rejected;
  f.hits = c.hits;
  f.normals = c.normals_coded;
  f.splits = c.triangles_split;
  if (coverage_exact) {
    const uint64_t degenerate_unsplit = c.culled_degenerate - c.culled_degenerate_split;
    f.fracs = 3 * (c.unsplit_fact_passes - degenerate_unsplit) + c.split_vertices;
    f.exact_claims = c.hits + c.exact_rejected;
  }

  auto n = [](uint64_t x) { return double(x); };
  f.stage[ST_VERTEX] = n(f.strip_vertices) * STAGE1;
  f.stage[ST_SPLIT] = n(f.triangles) * TRIANGLE_ENTRY + n(f.decided) * (SPLIT_MEASURE + split_depth_cost(k_max)) +
                      n(f.splits) * COVER_FITS64 + n(f.split_vertices) * (CHILD_VERTEX + CHILD_COVER);
  f.stage[ST_INDEX] = n(f.strip_vertices + f.split_vertices) * RAY_INDEX + n(f.fracs) * VERTEX_FRAC;
  f.stage[ST_T] = n(f.hits) * (NEAREST_VERTEX + T_PARAM);
  f.stage[ST_NORMAL] = n(f.cross_products) * FACE_CROSS + n(f.normals) * NORMAL_CODE;
  f.stage[ST_FACT] = n(f.fact_tests) * FACT + n(f.fact_passes) * RAY_OF + n(f.exact_claims) * CLAIM_EXACT;
  f.stage[ST_WRITE] = n(f.fact_passes) * FB_ADDRESS + n(f.hits) * FB_WRITE;
  return f;
}

Ops eq21a(double t_scene, int k, double t_ray, double rays, double s_sub) {
  const double v = double(dp::grid_vertex_count(k)), kk = double(dp::child_count(k));
  return t_scene * (3.0 * PAPER_VERTEX + (v - 3.0) * PAPER_CHILD_VERTEX + kk * PAPER_CMP) +
         (t_ray * rays * s_sub) * PAPER_T;
}

Ops eq21b(double rays, double s_sub, double t_ray) {
  return (rays * s_sub * t_ray) * (2.0 * SAARCOR_TRAV + SAARCOR_TRANS + 4.0 * SAARCOR_INTERS);
}

}  // namespace ptp::cost
