// Hardware-timed flips: the VSYNC edges a USB sync controller timestamps, put on a flip
// timeline with the pattern the projector loop flipped to for each. The loop's own flip times
// (render/ProjectorWindow, after swap + glFinish) say which pattern went out; the controller
// says exactly when the screen took it. Pairing: the software flip nearest an edge within half
// a display period (each used once). An edge with no such flip is a vsync the loop missed: the
// screen kept the previous pattern, so nothing is published and the previous flip lasts a
// period longer (the matcher calls a second frame under it a duplicate). Edges before the
// first software flip are not published either.
//
// HardwareFlipPump runs the fuser on a thread of its own, fed by a UsbSyncLink's events.
//
// Threading: one thread calls HardwareFlipFuser::onEdge() (the pump's), which publishes to
// `hardware`; the projector loop publishes to `software` from its own.
#pragma once

#include <atomic>
#include <cstdint>
#include <optional>
#include <thread>
#include <vector>

#include "fringe/core/clock.h"
#include "fringe/sync/flip_timeline.h"

namespace fringe::sync {

class HardwareFlipFuser {
 public:
  HardwareFlipFuser(const FlipTimeline& software, FlipTimeline& hardware, double display_period_s);
  // One VSYNC edge (in edge order). Call once the software flip for it has had time to be
  // published: half a display period (and a little) after the edge.
  void onEdge(uint64_t sequence, MonotonicTime edge);

  struct Stats {
    uint64_t edges = 0, paired = 0, held = 0, before_first_flip = 0;
  };
  Stats stats() const { return stats_; }

 private:
  const FlipTimeline& software_;
  FlipTimeline& hardware_;
  std::chrono::nanoseconds half_period_;
  std::optional<uint64_t> last_software_frame_;
  int last_pattern_ = -1;
  uint64_t published_ = 0;
  std::vector<ProjectorFlip> scratch_;
  Stats stats_;
};

class UsbSyncLink;

// Reads the link's events on a thread of its own (the link's only event reader while it runs)
// and hands each VSYNC edge to a HardwareFlipFuser once its software flip has surely been
// published: two thirds of a display period after the edge. Other events are let go.
// stop() (or the destructor) joins the thread; stop it before the link or the timelines go.
class HardwareFlipPump {
 public:
  HardwareFlipPump(UsbSyncLink& link, const FlipTimeline& software, FlipTimeline& hardware,
                   double display_period_s);
  ~HardwareFlipPump();
  HardwareFlipPump(const HardwareFlipPump&) = delete;
  HardwareFlipPump& operator=(const HardwareFlipPump&) = delete;

  void stop();
  // The fuser's counts; complete once stop() has returned.
  HardwareFlipFuser::Stats stats() const;

 private:
  void run();

  UsbSyncLink& link_;
  HardwareFlipFuser fuser_;
  std::chrono::nanoseconds ripe_after_;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> edges_{0}, paired_{0}, held_{0}, before_first_flip_{0};
  std::thread thread_;
};

}  // namespace fringe::sync
