#include "host/encode_history.hpp"

#include <cstring>
#include <stdexcept>

namespace ptp::host {

AttachGeometry::AttachGeometry() {
  // One history triangle in general position (its parallelogram corner distinct from its corners),
  // and for each edge and rotation field an attached start whose coded vertex is class 0's zero
  // residual (all-zero bits in the default format, where the reuse has the longest word), read
  // back through the decoder.
  const dp::StreamFormat f;
  dp::TriHistory h;
  const int32_t hv[3][3] = {{0, 0, 0}, {4, 0, 0}, {1, 4, 0}};
  h.push(hv[0], hv[1], hv[2]);
  const auto fail = [](const char* what) { throw std::logic_error(std::string("attached start geometry: ") + what); };
  bool from_set[3] = {false, false, false};
  for (uint32_t e = 0; e < 3; ++e) {
    bool j_set[3] = {false, false, false};
    for (uint32_t r = 0; r < 3; ++r) {
      uint64_t w[4] = {0, 0, 0, 0};
      uint64_t pos = 0;
      const auto put = [&](uint64_t v, int n) {
        w[pos >> 6] |= v << (pos & 63);
        if ((pos & 63) + uint64_t(n) > 64) w[(pos >> 6) + 1] |= v >> (64 - (pos & 63));
        pos += uint64_t(n);
      };
      put(0, 1);  // a short length field
      put(0, dp::STRIP_LEN_SHORT_BITS);
      put(dp::START_ATTACHED, dp::START_MODE_BITS);
      put(0, dp::HIST_BITS);  // the newest triangle
      put(e, dp::START_EDGE_BITS);
      put(r, dp::START_ROT_BITS);
      uint64_t rd = 0;
      int32_t x[3][3];
      dp::StartFields sf;
      (void)dp::read_strip_start(w, rd, f, h, x, sf);
      if (sf.mode != dp::START_ATTACHED || sf.edge != e || sf.rot != r || sf.vcode == dp::VCODE_REUSE)
        fail("the probe start did not read back as written");
      int news = 0;
      for (int i = 0; i < 3; ++i) {
        src[e][r][i] = NEW;
        for (uint8_t m = 0; m < 3; ++m)
          if (std::memcmp(x[i], hv[m], sizeof hv[m]) == 0) src[e][r][i] = m;
        news += src[e][r][i] == NEW;
      }
      if (news != 1) fail("a start is not two history vertices and a coded one");
      int j = 0;  // the edge's first vertex: the matched position whose successor is matched too
      while (src[e][r][j] == NEW || src[e][r][(j + 1) % 3] == NEW) ++j;
      const uint8_t a = src[e][r][j], b = src[e][r][(j + 1) % 3];
      if (a == b) fail("a start repeats a history vertex");
      if (from_set[e] && (from[e] != a || to[e] != b)) fail("the rotation changes the edge");
      from[e] = a;
      to[e] = b;
      opp[e] = uint8_t(3 - a - b);
      from_set[e] = true;
      const int32_t* n = x[(j + 2) % 3];
      for (int q = 0; q < 3; ++q)
        if (n[q] != dp::step_predict(hv[a][q], hv[b][q], hv[opp[e]][q], 0)) fail("the coded vertex is not the parallelogram");
      if (j_set[j]) fail("two rotations put the edge at one place");
      j_set[j] = true;
      rot_at[e][j] = uint8_t(r);
    }
  }
}

const AttachGeometry& AttachGeometry::get() {
  static const AttachGeometry g;
  return g;
}

void HistoryIndex::clear() {
  std::memset(head_, 0xff, sizeof head_);  // -1: empty
  synced_ = 0;
}

void HistoryIndex::sync(const uint32_t (*hist)[3], uint32_t head, uint64_t count) {
  const AttachGeometry& g = AttachGeometry::get();
  uint64_t n = count - synced_;
  if (n > uint64_t(dp::HIST_TRIS)) n = uint64_t(dp::HIST_TRIS);  // older ones are overwritten
  for (uint64_t i = n; i-- > 0;) {
    const uint32_t s = (head - 1u - uint32_t(i)) & uint32_t(dp::HIST_TRIS - 1);
    const uint32_t* t = hist[s];
    const uint32_t h[3] = {vhash(t[0]), vhash(t[1]), vhash(t[2])};
    for (int e = 0; e < 3; ++e) {
      const int id = int(3 * s) + e;
      const uint32_t key = ekey(h[g.from[e]], h[g.to[e]]);
      const int b = bucket(key);
      key_[id] = key;
      filed_[id] = ++filings_;
      next_[id] = head_[b];
      head_[b] = int16_t(id);
    }
  }
  synced_ = count;
}

int HistoryIndex::find(const uint32_t x[3], const uint32_t (*hist)[3], uint32_t head, Candidate* out) const {
  const AttachGeometry& g = AttachGeometry::get();
  int n = 0;
  const uint32_t hx[3] = {vhash(x[0]), vhash(x[1]), vhash(x[2])};
  for (uint32_t j = 0; j < 3; ++j) {
    const uint32_t u = x[j], w = x[(j + 1) % 3];
    const uint32_t key = ekey(hx[j], hx[(j + 1) % 3]);
    const int b = bucket(key);
    // the head is current while it is filed in this bucket; a later entry while it is older too
    const auto current = [&](int id, uint64_t before) { return id >= 0 && bucket(key_[id]) == b && filed_[id] < before; };
    for (int id = current(head_[b], ~uint64_t(0)) ? head_[b] : -1; id >= 0; id = current(next_[id], filed_[id]) ? next_[id] : -1) {
      if (key_[id] != key) continue;
      const uint32_t s = uint32_t(id) / 3, e = uint32_t(id) % 3;
      const uint32_t* t = hist[s];
      if (!same(u, t[g.from[e]]) || !same(w, t[g.to[e]])) continue;
      Candidate c{(head - 1u - s) & uint32_t(dp::HIST_TRIS - 1), e, g.rot_at[e][j], t[g.from[e]], t[g.to[e]], t[g.opp[e]], j};
      int i = n++;  // insertion by (k, e, j): the scan's order
      while (i > 0 && (out[i - 1].k > c.k || (out[i - 1].k == c.k && (out[i - 1].e > c.e ||
                                                                         (out[i - 1].e == c.e && out[i - 1].j > c.j))))) {
        out[i] = out[i - 1];
        --i;
      }
      out[i] = c;
    }
  }
  return n;
}

}  // namespace ptp::host
