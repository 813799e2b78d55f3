#pragma once
// The fast model: the bit-accurate datapath over the strip stream in a tight loop, no SystemC
// kernel, strips shared between threads. The frame-buffer rule is a minimum of keys, so the
// result does not depend on the number of threads or the order of strips.
#include <cstdint>

#include "hw/datapath/processor.hpp"
#include "models/fb/framebuffer.hpp"

namespace ptp::fast {

struct StripView {           // a stream of standard strips of grid vertices
  const int32_t* xyz = nullptr;
  const uint32_t* begin = nullptr;  // strip s covers vertices [begin[s], begin[s+1])
  std::size_t strips = 0;
};

struct Result {
  dp::Counters counters;
  double seconds = 0.0;      // wall time
  double cpu_seconds = 0.0;  // CPU time of the workers, summed (the work itself, whatever the load)
  int threads = 1;
};

// Renders the stream into fb (which must already be reset to the frame's size). threads <= 0
// means one per hardware core.
Result run(const dp::FrameRegs& regs, const StripView& stream, FrameBuffer& fb, int threads = 0);

// The same for the offset-encoded stream (eq. 2): the decoder runs in the loop, one chunk of the
// stream per work item, so the stream stays in its encoded form in memory.
Result run(const dp::FrameRegs& regs, const dp::StreamView& stream, FrameBuffer& fb, int threads = 0);

}  // namespace ptp::fast
