// Hardware-timed flips: the VSYNC edges a USB sync controller timestamps, put on a flip
// timeline with the pattern the projector loop flipped to for each. The loop's own flip times
// (render/ProjectorWindow, after swap + glFinish) say which pattern went out; the controller
// says exactly when the screen took it. Pairing: the software flip nearest an edge within half
// a display period (each used once). An edge with no such flip is a vsync the loop missed: the
// screen kept the previous pattern, so nothing is published and the previous flip lasts a
// period longer (the matcher calls a second frame under it a duplicate). Edges before the
// first software flip are not published either.
//
// Threading: the link's events are read by one thread (pump()), which publishes to `hardware`;
// the projector loop publishes to `software` from its own.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "fringe/core/clock.h"
#include "fringe/sync/flip_timeline.h"

namespace fringe::pipeline {

class HardwareFlipFuser {
 public:
  HardwareFlipFuser(const sync::FlipTimeline& software, sync::FlipTimeline& hardware,
                    double display_period_s);
  // One VSYNC edge (in edge order). Call once the software flip for it has had time to be
  // published: half a display period (and a little) after the edge.
  void onEdge(uint64_t sequence, MonotonicTime edge);

  struct Stats {
    uint64_t edges = 0, paired = 0, held = 0, before_first_flip = 0;
  };
  Stats stats() const { return stats_; }

 private:
  const sync::FlipTimeline& software_;
  sync::FlipTimeline& hardware_;
  std::chrono::nanoseconds half_period_;
  std::optional<uint64_t> last_software_frame_;
  int last_pattern_ = -1;
  uint64_t published_ = 0;
  std::vector<sync::ProjectorFlip> scratch_;
  Stats stats_;
};

}  // namespace fringe::pipeline
