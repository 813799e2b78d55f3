// libFuzzer target: the .uts reader and the stream decoder. Any input must give a scene or a
// ptp::Error; a crash, a hang or a sanitizer report is a finding.
//
// A mutated file almost never keeps its SHA-256, so the reader would refuse nearly every input at
// the checksum and the fuzzer would never reach the header checks, the chunk table or the stream
// validator. Hence the first byte selects: even = the rest of the input as it is; odd = the rest
// with its last 32 bytes replaced by the SHA-256 of the bytes before them (a forged, valid
// checksum: what a buggy or malicious writer could produce).
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include <openssl/evp.h>

#include "host/encode.hpp"
#include "host/uts_file.hpp"
#include "models/util/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  std::string file(reinterpret_cast<const char*>(data + 1), size - 1);
  if ((data[0] & 1) && file.size() >= 32) {
    unsigned char md[32];
    unsigned int len = 0;
    EVP_MD_CTX* ctx = EVP_MD_CTX_new();
    EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr);
    EVP_DigestUpdate(ctx, file.data(), file.size() - 32);
    EVP_DigestFinal_ex(ctx, md, &len);
    EVP_MD_CTX_free(ctx);
    file.replace(file.size() - 32, 32, reinterpret_cast<const char*>(md), 32);
  }
  std::istringstream in(file);
  try {
    const ptp::host::PreparedScene sc = ptp::host::read_uts(in, "fuzz.uts");
    // A file that passed validation must decode cleanly.
    (void)ptp::host::decode_triangles(sc.stream.view());
  } catch (const ptp::Error&) {
  }
  return 0;
}
