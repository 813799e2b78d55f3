#include "models/cycle/vcd_tracer.hpp"

#include <cerrno>
#include <cstring>
#include <cstdlib>
#include <ctime>

#include "models/util/error.hpp"

namespace ptp::cycle {

namespace {
std::string vcd_id(std::size_t n) {  // printable identifier codes '!'..'~'
  std::string s;
  do {
    s.push_back(char(33 + n % 94));
    n /= 94;
  } while (n);
  return s;
}
void append_value(std::string& buf, uint64_t v, int width, const std::string& id) {
  if (width == 1) {
    buf.push_back(v & 1 ? '1' : '0');
  } else {
    buf.push_back('b');
    int top = width - 1;
    while (top > 0 && !((v >> top) & 1)) --top;  // no leading zeros
    for (int b = top; b >= 0; --b) buf.push_back(((v >> b) & 1) ? '1' : '0');
    buf.push_back(' ');
  }
  buf += id;
  buf.push_back('\n');
}
uint64_t mask_of(int width) { return width >= 64 ? ~uint64_t(0) : ((uint64_t(1) << width) - 1); }
}  // namespace

VcdTracer::VcdTracer(sc_core::sc_module_name n) : sc_core::sc_module(n) {
  // Static sensitivity to arm_ only (open() notifies it); while a trace is open each call asks for
  // the next falling edge, so an idle tracer costs the clock's edges nothing.
  SC_METHOD(sample);
  sensitive << arm_;
  dont_initialize();
}

VcdTracer::~VcdTracer() {
  if (file_) {
    std::fclose(file_);
    std::remove(tmp_path_.c_str());
  }
}

void VcdTracer::open(const std::string& path, uint64_t from, uint64_t to, const std::vector<std::string>& modules,
                     const sc_core::sc_time& period, const bool* released, const sc_core::sc_time* t_release) {
  if (file_) close();
  if (from >= to) throw Error("VCD window: the first cycle (" + std::to_string(from) +
                              ") must come before the end (" + std::to_string(to) + ")");
  sel_.clear();
  for (std::size_t i = 0; i < probes_.size(); ++i) {
    bool keep = modules.empty();
    for (const std::string& m : modules)
      if (probes_[i].scope.find(m) != std::string::npos) keep = true;
    if (keep) sel_.push_back(i);
  }
  if (sel_.empty()) {
    std::string list;
    for (const std::string& m : modules) list += (list.empty() ? "" : ",") + m;
    throw Error("VCD module filter '" + list + "' matches no traced block (blocks: port, dispatch, decoder, vertex, index, "
                "splitter, tn, fact, fb, readback; units u_0, u_1, ...)");
  }
  path_ = path;
  tmp_path_ = path + ".tmp";
  file_ = std::fopen(tmp_path_.c_str(), "wb");
  if (!file_) throw Error("cannot write VCD file '" + path + "': " + std::strerror(errno));
  from_ = from;
  to_ = to;
  period_ = period;
  released_ = released;
  t0_ = t_release;
  period_ps_ = uint64_t(period.to_seconds() * 1e12 + 0.5);
  first_ = true;
  bytes_ = 0;
  ids_.assign(probes_.size(), std::string());
  last_.assign(probes_.size(), 0);
  buf_.clear();
  // header: one $scope per dotted component, probes sorted by scope as registered
  // The wall clock, or SOURCE_DATE_EPOCH (the reproducible-builds convention) when it is set, so
  // two runs of the same input can give byte-identical VCD files.
  std::time_t now = std::time(nullptr);
  if (const char* epoch = std::getenv("SOURCE_DATE_EPOCH")) {
    char* end = nullptr;
    const long long e = std::strtoll(epoch, &end, 10);
    if (end != epoch && *end == '\0' && e >= 0) now = std::time_t(e);
  }
  char date[64];
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M:%S", std::gmtime(&now));
  buf_ += "$date ";
  buf_ += date;
  buf_ += " $end\n$version ptp cycle model (hw/modules), SystemC ";
  buf_ += sc_core::sc_version();
  buf_ += " $end\n$comment one sample per clock after the rising edge; cycles ";
  buf_ += std::to_string(from) + " to " + (to == UINT64_MAX ? std::string("end") : std::to_string(to - 1));
  buf_ += " $end\n$timescale 1ps $end\n";
  std::vector<std::string> open_scope;
  auto split = [](const std::string& s) {
    std::vector<std::string> out;
    std::size_t b = 0;
    while (true) {
      const std::size_t e = s.find('.', b);
      out.push_back(s.substr(b, e == std::string::npos ? std::string::npos : e - b));
      if (e == std::string::npos) break;
      b = e + 1;
    }
    return out;
  };
  std::size_t next_id = 0;
  clk_id_ = vcd_id(next_id++);
  buf_ += "$scope module top $end\n$var wire 1 " + clk_id_ + " clk $end\n";
  open_scope.push_back("top");
  for (std::size_t i : sel_) {
    const Probe& p = probes_[i];
    const std::vector<std::string> want = split(p.scope);
    std::size_t common = 0;
    while (common < want.size() && common < open_scope.size() && want[common] == open_scope[common]) ++common;
    while (open_scope.size() > common) {
      buf_ += "$upscope $end\n";
      open_scope.pop_back();
    }
    for (std::size_t k = common; k < want.size(); ++k) {
      buf_ += "$scope module " + want[k] + " $end\n";
      open_scope.push_back(want[k]);
    }
    ids_[i] = vcd_id(next_id++);
    buf_ += "$var wire " + std::to_string(p.width) + " " + ids_[i] + " " + p.name;
    if (p.width > 1) buf_ += " [" + std::to_string(p.width - 1) + ":0]";
    buf_ += " $end\n";
  }
  while (!open_scope.empty()) {
    buf_ += "$upscope $end\n";
    open_scope.pop_back();
  }
  buf_ += "$enddefinitions $end\n";
  flush_buf();
  arm_.notify(sc_core::SC_ZERO_TIME);  // from now on sampling at every falling edge
}

void VcdTracer::flush_buf() {
  if (!file_ || buf_.empty()) return;
  if (std::fwrite(buf_.data(), 1, buf_.size(), file_) != buf_.size()) {
    std::fclose(file_);
    file_ = nullptr;
    std::remove(tmp_path_.c_str());
    throw Error("cannot write VCD file '" + path_ + "': " + std::strerror(errno));
  }
  bytes_ += buf_.size();
  buf_.clear();
}

uint64_t VcdTracer::close() {
  if (!file_) return bytes_;
  flush_buf();
  const bool ok = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!ok || std::rename(tmp_path_.c_str(), path_.c_str()) != 0) {
    std::remove(tmp_path_.c_str());
    throw Error("cannot write VCD file '" + path_ + "': " + std::strerror(errno));
  }
  return bytes_;
}

void VcdTracer::sample() {
  if (!file_) return;  // dormant until open()
  next_trigger(clk.negedge_event());
  if (!*released_ || !clk.negedge()) return;  // (open() wakes it between edges)
  const sc_core::sc_time now = sc_core::sc_time_stamp();
  if (now < *t0_) return;
  // the falling edge half a period after rising edge c
  const uint64_t c = uint64_t((now - *t0_) / period_);
  if (c < from_ || c >= to_) return;

  const uint64_t t = c * period_ps_;
  buf_ += '#';
  buf_ += std::to_string(t);
  buf_ += '\n';
  if (first_) {
    buf_ += "$dumpvars\n";
    append_value(buf_, 1, 1, clk_id_);
    for (std::size_t i : sel_) {
      const Probe& p = probes_[i];
      const uint64_t v = p.get() & mask_of(p.width);
      last_[i] = v;
      append_value(buf_, v, p.width, ids_[i]);
    }
    buf_ += "$end\n";
    first_ = false;
  } else {
    append_value(buf_, 1, 1, clk_id_);
    for (std::size_t i : sel_) {
      const Probe& p = probes_[i];
      const uint64_t v = p.get() & mask_of(p.width);
      if (v != last_[i]) {
        last_[i] = v;
        append_value(buf_, v, p.width, ids_[i]);
      }
    }
  }
  buf_ += '#';
  buf_ += std::to_string(t + period_ps_ / 2);
  buf_ += '\n';
  append_value(buf_, 0, 1, clk_id_);
  if (buf_.size() > (1u << 20)) flush_buf();
}

}  // namespace ptp::cycle
