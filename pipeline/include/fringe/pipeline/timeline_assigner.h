// Software (or hardware-timed) sync for the pipeline: each camera frame's pattern found on the
// projector's flip timeline by sync::FrameMatcher, on the framer thread (PipelineOptions::
// assign_patterns). A frame whose next flip is not on the timeline yet waits for it, at most
// max_wait (after a timeout, 1 ms until the timeline moves again); frames that are not
// assigned keep pattern -1 and are excluded by the window.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>

#include "fringe/core/frame.h"
#include "fringe/sync/flip_timeline.h"
#include "fringe/sync/frame_matcher.h"

namespace fringe::pipeline {

class TimelineAssigner {
 public:
  // `timeline` is borrowed and must outlive the pipeline.
  TimelineAssigner(const sync::FlipTimeline& timeline, sync::FrameMatcher matcher,
                   std::chrono::milliseconds max_wait = std::chrono::milliseconds(50));
  void assign(Frame& frame);  // framer thread

  // Frames by match status (index: sync::MatchStatus), and the longest wait for a flip.
  struct Stats {
    std::array<uint64_t, 6> by_status{};
    uint64_t timed_out = 0;  // still pending after max_wait (counted as no projector data)
    double longest_wait_ms = 0;
    uint64_t total() const;
  };
  Stats stats() const;  // any thread

 private:
  const sync::FlipTimeline& timeline_;
  sync::FrameMatcher matcher_;
  std::chrono::milliseconds max_wait_;
  bool timeline_stalled_ = false;  // the last frame timed out waiting (framer thread only)
  std::array<std::atomic<uint64_t>, 6> by_status_{};
  std::atomic<uint64_t> timed_out_{0};
  std::atomic<double> longest_wait_ms_{0};
};

}  // namespace fringe::pipeline
