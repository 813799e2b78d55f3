#include "models/util/atomic_file.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <unistd.h>

#include "models/util/error.hpp"

namespace ptp {

void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& fill) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error("cannot create " + path + ": " + std::strerror(errno));
    try {
      fill(out);
      out.flush();
      if (!out) throw Error("write failed");
    } catch (const std::exception& e) {
      out.close();
      std::remove(tmp.c_str());
      throw Error("cannot write " + path + ": " + e.what());
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw Error("cannot write " + path + ": " + why);
  }
}

}  // namespace ptp
