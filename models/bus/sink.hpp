#pragma once
// The processor side of the bus model: whatever consumes the stream. The bus target calls
// consume() for each burst in stream order, when the burst leaves the input FIFO; the returned
// seconds are how long the consumer is busy with it (the next burst is not taken before). The lead
// can plug in the fast model (cost per triangle) or the cycle-accurate pipeline here. In AT the
// call is made from an SC_THREAD, in LT from b_transport: either may also call sc_core::wait()
// (time spent in wait() counts as busy time too).
#include <cstddef>
#include <cstdint>
#include <limits>

namespace ptp::bus {

struct StreamSink {
  virtual ~StreamSink() = default;
  // Called once before a frame's stream.
  virtual void begin_frame() {}
  // `data` may be null when the host streams synthetic bytes.
  virtual double consume(const std::uint8_t* data, std::size_t bytes) = 0;
  // Fills a frame-buffer read-back burst (may leave it untouched).
  virtual void read_frame_buffer(std::uint64_t offset, std::uint8_t* dst, std::size_t bytes) {}
  // Clock cycles consumed so far in this frame (0 if the sink has no clock).
  virtual std::uint64_t cycles() const { return 0; }
  // A consumer that lives in simulated time (it wait()s until it has taken a burst: the
  // co-simulated hardware) rather than returning its busy time. In LT the target then
  // synchronises each burst to its arrival and queues it in the FIFO for its consumer thread, as
  // in AT, so back-pressure (FIFO full, credits) is counted the same way in both styles.
  virtual bool timed() const { return false; }
  // The seconds the consumer needed for the stream, were it never starved (the pipeline's
  // demand, what bound_by compares with the bus); negative: the time bursts spent being consumed.
  virtual double busy_seconds() const { return -1; }
};

// A consumer of fixed byte rate: units x triangles/clock x clock x bits/triangle / 8 bytes per
// second. rate_bytes_per_s = +inf consumes instantly.
class RateSink : public StreamSink {
 public:
  RateSink(double clock_hz, double bytes_per_cycle) : clock_hz_(clock_hz), bytes_per_cycle_(bytes_per_cycle) {}
  static RateSink infinite() { return RateSink(0, std::numeric_limits<double>::infinity()); }
  void begin_frame() override { bytes_ = 0; }
  double consume(const std::uint8_t*, std::size_t bytes) override {
    bytes_ += bytes;
    if (!(bytes_per_cycle_ < std::numeric_limits<double>::infinity())) return 0;
    return double(bytes) / bytes_per_cycle_ / clock_hz_;
  }
  std::uint64_t cycles() const override {
    if (!(bytes_per_cycle_ < std::numeric_limits<double>::infinity())) return 0;
    return std::uint64_t(double(bytes_) / bytes_per_cycle_ + 0.999999);
  }
  double bytes_per_second() const { return bytes_per_cycle_ * clock_hz_; }

 private:
  double clock_hz_, bytes_per_cycle_;
  std::uint64_t bytes_ = 0;
};

}  // namespace ptp::bus
