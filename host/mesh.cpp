// The host's mesh and its measures (host/mesh.hpp), used by every stage.
#include "host/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "host/parallel.hpp"
#include "models/util/error.hpp"

namespace ptp::host {
namespace mesh_detail {

void check_indices(const Mesh& m, const char* who) {
  const std::size_t n = m.positions.size();
  for (const auto& t : m.triangles)
    if (t[0] >= n || t[1] >= n || t[2] >= n)
      throw ptp::Error(std::string(who) + ": triangle references vertex beyond the " + std::to_string(n) +
                       " positions of the mesh");
}

}  // namespace mesh_detail

using mesh_detail::check_indices;
using mesh_detail::len2;

// ==========================================================================================
// Measures
// ==========================================================================================

Bounds bounds(const Mesh& m) {
  Bounds b;
  if (m.positions.empty()) return b;
  b.lo = b.hi = m.positions.front();
  for (const auto& p : m.positions) {
    b.lo = glm::min(b.lo, p);
    b.hi = glm::max(b.hi, p);
  }
  return b;
}

double surface_area(const Mesh& m) {
  check_indices(m, "surface_area");
  double a = 0.0;
  for (const auto& t : m.triangles) {
    const glm::dvec3& p0 = m.positions[t[0]];
    a += 0.5 * glm::length(glm::cross(m.positions[t[1]] - p0, m.positions[t[2]] - p0));
  }
  return a;
}

double longest_edge(const Mesh& m) {
  check_indices(m, "longest_edge");
  const unsigned S = slice_count(m.triangles.size(), 0);
  std::vector<double> l(S, 0.0);  // per slice (a maximum: the same whatever the slices)
  parallel_slices(m.triangles.size(), S, [&](unsigned s, std::size_t b, std::size_t e) {
    double mx = 0.0;  // (in a register: the slices' l[s] share a cache line)
    for (std::size_t i = b; i < e; ++i) {
      const auto& t = m.triangles[i];
      for (int k = 0; k < 3; ++k) mx = std::max(mx, len2(m.positions[t[k]], m.positions[t[(k + 1) % 3]]));
    }
    l[s] = mx;
  });
  return std::sqrt(*std::max_element(l.begin(), l.end()));
}

std::vector<glm::dvec3> vertex_normals(const Mesh& m) {
  std::vector<glm::dvec3> n(m.positions.size(), glm::dvec3(0.0));
  for (const auto& t : m.triangles) {
    const glm::dvec3 c = glm::cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]);
    for (uint32_t v : t) n[v] += c;  // |c| = 2 area: area weighting
  }
  for (auto& x : n) {
    const double l = glm::length(x);
    x = l > 0 ? x / l : glm::dvec3(0.0);
  }
  return n;
}

// ==========================================================================================
// Adjacency: triangles t and u are neighbours across edge {a,b} when t has the directed edge
// (a,b), u has (b,a), and each of these directed edges occurs in exactly one triangle
// (consistently oriented, manifold edge). Walking a strip (host/encode.cpp) needs no swaps: the
// next triangle is always the neighbour across the edge formed by the strip's last two vertices,
// and because neighbours are consistently oriented the alternating winding comes out right by
// itself.
// ==========================================================================================

std::vector<uint32_t> triangle_neighbours(const Mesh& m) {
  const std::size_t nt = m.triangles.size();
  const std::size_t nv = m.positions.size();
  const auto& T = m.triangles;
  constexpr uint32_t NONE = UINT32_MAX;
  // Vertex -> incident triangles (CSR).
  std::vector<uint32_t> vstart(nv + 1, 0), vtri(3 * nt);
  for (const auto& t : T)
    for (uint32_t v : t) ++vstart[v + 1];
  for (std::size_t v = 0; v < nv; ++v) vstart[v + 1] += vstart[v];
  {
    std::vector<uint32_t> fill(vstart.begin(), vstart.end() - 1);
    for (std::size_t i = 0; i < nt; ++i)
      for (uint32_t v : T[i]) vtri[fill[v]++] = static_cast<uint32_t>(i);
  }
  auto degenerate = [&](uint32_t t) {
    const auto& x = T[t];
    return x[0] == x[1] || x[1] == x[2] || x[0] == x[2];
  };

  // nbr[3t+k]: neighbour across edge (T[t][k], T[t][k+1]) = (a, b). (a,b) must be unique around a;
  // exactly one (b,a) around b. A triangle with either directed edge has a, so both are counted
  // around a: in a non-degenerate triangle u that has a, (a,b) is "b follows a" and (b,a) is
  // "b precedes a". Vertex by vertex (both cores): the fan of a is read once for all its edges.
  std::vector<uint32_t> nbr(3 * nt, NONE);
  parallel_for(nv, 0, [&](std::size_t lo, std::size_t hi) {
    std::vector<uint32_t> fan, next, prev;
    std::vector<uint8_t> slot;
    for (std::size_t a = lo; a < hi; ++a) {
      fan.clear();
      next.clear();
      prev.clear();
      slot.clear();
      for (uint32_t j = vstart[a]; j < vstart[a + 1]; ++j) {
        const uint32_t u = vtri[j];
        if (degenerate(u)) continue;
        const auto& x = T[u];
        const int ka = x[0] == a ? 0 : x[1] == a ? 1 : 2;
        fan.push_back(u);
        next.push_back(x[(ka + 1) % 3]);
        prev.push_back(x[(ka + 2) % 3]);
        slot.push_back(uint8_t(ka));
      }
      const std::size_t d = fan.size();
      for (std::size_t i = 0; i < d; ++i) {
        const uint32_t b = next[i];
        int same = 0, opp = 0;
        uint32_t found = NONE;
        for (std::size_t j = 0; j < d; ++j) {
          if (next[j] == b) ++same;
          if (prev[j] == b) {
            ++opp;
            found = fan[j];
          }
        }
        if (same == 1 && opp == 1 && found != fan[i]) nbr[3 * std::size_t(fan[i]) + slot[i]] = found;
      }
    }
  });
  return nbr;
}

}  // namespace ptp::host
