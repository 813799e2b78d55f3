#pragma once
// The frame of the two occlusion passes (host/occlusion.hpp) over the bus: pass 1's transfer
// (stream down, its read-back up), the host's pyramid and tests, then pass 2's transfer.
#include "models/bus/frame_timing.hpp"
#include "models/fb/framebuffer.hpp"

namespace ptp {

// a, then host_s of host work, then b (null: none, only the host work is added). Byte and time
// accounts add up; bound_by names the largest of the bus, the pipeline and the host.
bus::FrameTiming chain_frames(const bus::FrameTiming& a, const bus::FrameTiming* b, double host_s, double budget_ms);

// into = min(into, from) per sample: the frame buffer's own rule (nearest t, then smaller normal
// code), so merging read-backs equals rendering both into one frame buffer.
void merge_min(FrameBuffer& into, const FrameBuffer& from);

}  // namespace ptp
