#include "tb/two_pass.hpp"

#include <algorithm>

#include "models/util/error.hpp"

namespace ptp {

bus::FrameTiming chain_frames(const bus::FrameTiming& a, const bus::FrameTiming* b, double host_s, double budget_ms) {
  bus::FrameTiming r = a;
  if (b) {
    r.stream_bytes += b->stream_bytes;
    r.fb_bytes += b->fb_bytes;
    r.write_bursts += b->write_bursts;
    r.read_bursts += b->read_bursts;
    r.down_sent_bytes += b->down_sent_bytes;
    r.down_received_bytes += b->down_received_bytes;
    r.up_sent_bytes += b->up_sent_bytes;
    r.up_received_bytes += b->up_received_bytes;
    r.overhead_bytes += b->overhead_bytes;
    r.payload_consumed += b->payload_consumed;
    r.fb_payload_received += b->fb_payload_received;
    r.write_responses += b->write_responses;
    r.bus_bytes += b->bus_bytes;
    r.fifo_full_count += b->fifo_full_count;
    r.bytes_by_budget += b->bytes_by_budget;  // (b was simulated with the budget a and the host left it)
    r.bus_seconds += b->bus_seconds;
    r.bus_ideal_seconds += b->bus_ideal_seconds;
    r.stall_seconds += b->stall_seconds;
    r.wire_seconds += b->wire_seconds;
    r.pipeline_seconds += b->pipeline_seconds;
    r.pipeline_cycles += b->pipeline_cycles;
    r.frame_seconds += b->frame_seconds;
    r.sim_wall_seconds += b->sim_wall_seconds;
  }
  r.frame_seconds += host_s;
  if (1e3 * (a.frame_seconds + host_s) > budget_ms) r.bytes_by_budget = a.bytes_by_budget;
  r.fps = r.frame_seconds > 0 ? 1.0 / r.frame_seconds : 0.0;
  r.meets_frame_budget = r.frame_seconds * 1e3 <= budget_ms;
  r.bus_utilisation = r.frame_seconds > 0 ? r.wire_seconds / r.frame_seconds : 0.0;
  const double bus_s = r.bus_ideal_seconds, pipe_s = r.pipeline_seconds;
  r.bound_by = host_s > bus_s && host_s > pipe_s ? "host" : (pipe_s > bus_s ? "pipeline" : "bus");
  return r;
}

void merge_min(FrameBuffer& into, const FrameBuffer& from) {
  if (into.key.size() != from.key.size()) throw Error("internal: merging frame buffers of different sizes");
  for (std::size_t i = 0; i < into.key.size(); ++i) into.key[i] = std::min(into.key[i], from.key[i]);
}

}  // namespace ptp
