#include "models/fb/framebuffer.hpp"

#include <cstring>
#include <fstream>
#include <openssl/evp.h>

#include "hw/datapath/datapath.hpp"
#include "models/util/atomic_file.hpp"
#include "models/util/error.hpp"

namespace ptp {

namespace {
constexpr char MAGIC[8] = {'P', 'T', 'P', 'F', 'B', '\0', '\r', '\n'};
constexpr uint32_t VERSION = 1;
constexpr uint32_t HEADER_BYTES = 64;

void put32(unsigned char* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = (unsigned char)(v >> (8 * i));
}
uint32_t get32(const unsigned char* p) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= uint32_t(p[i]) << (8 * i);
  return v;
}

// Serialises samples [first, first + n) as (t, N) little-endian pairs.
void payload_chunk(const FrameBuffer& fb, std::size_t first, std::size_t n, std::vector<unsigned char>& buf) {
  buf.resize(8 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const uint64_t k = fb.key[first + i];
    put32(&buf[8 * i], dp::fb_key_t(k));
    put32(&buf[8 * i + 4], dp::fb_key_normal(k));
  }
}

template <class F>
void for_payload(const FrameBuffer& fb, F&& f) {
  std::vector<unsigned char> buf;
  const std::size_t chunk = 1 << 16;
  for (std::size_t i = 0; i < fb.key.size(); i += chunk) {
    const std::size_t n = std::min(chunk, fb.key.size() - i);
    payload_chunk(fb, i, n, buf);
    f(buf);
  }
}
}  // namespace

void FrameBuffer::reset(int w, int h, int s) {
  width = w;
  height = h;
  S = s;
  key.assign(std::size_t(ws()) * hs(), dp::FB_EMPTY);
}

std::size_t FrameBuffer::samples_written() const {
  std::size_t n = 0;
  for (uint64_t k : key) n += (k != dp::FB_EMPTY);
  return n;
}

std::string fb_sha256(const FrameBuffer& fb) {
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr);
  for_payload(fb, [&](const std::vector<unsigned char>& b) { EVP_DigestUpdate(ctx, b.data(), b.size()); });
  unsigned char md[32];
  unsigned int len = 0;
  EVP_DigestFinal_ex(ctx, md, &len);
  EVP_MD_CTX_free(ctx);
  static const char* hex = "0123456789abcdef";
  std::string s;
  for (unsigned i = 0; i < len; ++i) {
    s += hex[md[i] >> 4];
    s += hex[md[i] & 15];
  }
  return s;
}

void write_fb_file(const FrameBuffer& fb, const std::string& path) {
  write_file_atomic(path, [&](std::ostream& out) {
    unsigned char h[HEADER_BYTES] = {};
    std::memcpy(h, MAGIC, 8);
    put32(h + 8, VERSION);
    put32(h + 12, HEADER_BYTES);
    put32(h + 16, uint32_t(fb.width));
    put32(h + 20, uint32_t(fb.height));
    put32(h + 24, uint32_t(fb.S));
    put32(h + 28, uint32_t(fb.t_shift));
    put32(h + 32, uint32_t(dp::T_BITS));
    put32(h + 36, uint32_t(dp::NORMAL_BITS));
    std::memcpy(h + 40, &fb.delta_l, 8);  // IEEE-754 double, little-endian host
    out.write(reinterpret_cast<const char*>(h), HEADER_BYTES);
    for_payload(fb, [&](const std::vector<unsigned char>& b) {
      out.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
    });
  });
}

FrameBuffer read_fb_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot open frame buffer " + path);
  unsigned char h[HEADER_BYTES];
  if (!in.read(reinterpret_cast<char*>(h), HEADER_BYTES) || std::memcmp(h, MAGIC, 8) != 0)
    throw Error(path + ": not a ptp frame buffer (bad magic)");
  if (get32(h + 8) != VERSION) throw Error(path + ": unsupported frame-buffer version " + std::to_string(get32(h + 8)));
  FrameBuffer fb;
  const uint32_t w = get32(h + 16), hh = get32(h + 20), s = get32(h + 24);
  if (w == 0 || hh == 0 || s == 0 || w > 65536 || hh > 65536 || s > 16)
    throw Error(path + ": implausible frame-buffer size");
  fb.reset(int(w), int(hh), int(s));
  fb.t_shift = int(get32(h + 28));
  std::memcpy(&fb.delta_l, h + 40, 8);
  std::vector<unsigned char> buf(8 * std::size_t(1 << 16));
  for (std::size_t i = 0; i < fb.key.size();) {
    const std::size_t n = std::min<std::size_t>(1 << 16, fb.key.size() - i);
    if (!in.read(reinterpret_cast<char*>(buf.data()), std::streamsize(8 * n)))
      throw Error(path + ": truncated frame buffer");
    for (std::size_t j = 0; j < n; ++j) fb.key[i + j] = dp::fb_key(get32(&buf[8 * j]), get32(&buf[8 * j + 4]));
    i += n;
  }
  return fb;
}

}  // namespace ptp
