// What travels on a StageVertex channel (hw::StageVertex's fields; the RTL tests stay SystemC-free)
// and how it meets a Verilated block's ports: the index unit gives it (out_data_*), the index unit
// and the splitter take it (in_data_*). One mapping for every test that drives or reads it.
#pragma once

#include <cstdint>

#include "hw/datapath/datapath.hpp"

namespace ptp::test {

struct StageVertexPorts {
  int32_t v[3] = {0, 0, 0};
  dp::VertexState s{};
  dp::VertexIndex n{0, 0};
  bool first = false, swap = false, eop = false;
  bool operator==(const StageVertexPorts& o) const {
    return v[0] == o.v[0] && v[1] == o.v[1] && v[2] == o.v[2] && s.r[0] == o.s.r[0] && s.r[1] == o.s.r[1] &&
           s.r[2] == o.s.r[2] && s.l == o.s.l && s.d_z == o.s.d_z && s.d_y == o.s.d_y && n.n_z == o.n.n_z &&
           n.n_y == o.n.n_y && first == o.first && swap == o.swap && eop == o.eop;
  }
};

// The block's output port, as the record.
template <class M>
StageVertexPorts read_stage_vertex_out(const M& m) {
  StageVertexPorts x;
  x.v[0] = int32_t(m.out_data_v0);
  x.v[1] = int32_t(m.out_data_v1);
  x.v[2] = int32_t(m.out_data_v2);
  x.s.r[0] = int64_t(m.out_data_r0);
  x.s.r[1] = int64_t(m.out_data_r1);
  x.s.r[2] = int64_t(m.out_data_r2);
  x.s.l = int64_t(m.out_data_l);
  x.s.d_z = int64_t(m.out_data_d_z);
  x.s.d_y = int64_t(m.out_data_d_y);
  x.n.n_z = int32_t(m.out_data_n_z);
  x.n.n_y = int32_t(m.out_data_n_y);
  x.first = m.out_data_first;
  x.swap = m.out_data_swap;
  x.eop = m.out_data_eop;
  return x;
}

// The record onto the block's input port.
template <class M>
void write_stage_vertex_in(M& m, const StageVertexPorts& x) {
  m.in_data_v0 = uint32_t(x.v[0]);
  m.in_data_v1 = uint32_t(x.v[1]);
  m.in_data_v2 = uint32_t(x.v[2]);
  m.in_data_r0 = uint64_t(x.s.r[0]);
  m.in_data_r1 = uint64_t(x.s.r[1]);
  m.in_data_r2 = uint64_t(x.s.r[2]);
  m.in_data_l = uint64_t(x.s.l);
  m.in_data_d_z = uint64_t(x.s.d_z);
  m.in_data_d_y = uint64_t(x.s.d_y);
  m.in_data_n_z = uint32_t(x.n.n_z);
  m.in_data_n_y = uint32_t(x.n.n_y);
  m.in_data_first = x.first;
  m.in_data_swap = x.swap;
  m.in_data_eop = x.eop;
}

}  // namespace ptp::test
