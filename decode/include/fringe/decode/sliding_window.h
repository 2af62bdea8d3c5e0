// Sliding-window framing of a camera stream: every new frame plus the two before it form one
// decode window, so each camera frame yields a depth frame. A window is only formed from
// frames that provably show consecutive patterns: each frame's sequence number must follow the
// previous frame's by one and its pattern index must follow by one (mod the cycle). Anything
// else — a dropped frame, a repeat, a frame out of order, an unknown pattern — restarts the
// window at that frame, and the reason is counted; nothing is ever guessed.
//
// Accounting: every frame pushed is exactly one of
//   completes a window             -> windows
//   still filling after a (re)start -> filling, by the reason of the restart that began it
//   has an unknown pattern          -> unknown_pattern (and restarts)
// so frames = windows + filling_total + unknown_pattern.
//
// Threading: one thread pushes. The windows returned share the frames (SharedFrame), so a
// frame's buffer goes back to its pool when the last window holding it is done.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "fringe/core/frame.h"

namespace fringe::decode {

struct DecodeWindow {
  std::array<SharedFrame, 3> by_pattern;  // the window's frames in pattern order 0, 1, 2
  SharedFrame newest;                     // the frame that completed it
  SharedFrame cycle_before;   // the frame one cycle before the newest (same pattern): motion check;
                              // may be empty
  uint64_t sequence = 0;      // newest frame's
  MonotonicTime timestamp{};  // newest frame's
};

enum class RestartReason { kStart, kSequenceGap, kPatternMismatch, kUnknownPattern };

struct SlidingWindowStats {
  uint64_t frames = 0, windows = 0, unknown_pattern = 0;
  uint64_t filling_after_start = 0, filling_after_gap = 0, filling_after_pattern = 0;
  uint64_t restarts_gap = 0, restarts_pattern = 0;  // restarts other than the first start
  uint64_t fillingTotal() const {
    return filling_after_start + filling_after_gap + filling_after_pattern;
  }
};

class SlidingWindow {
 public:
  std::optional<DecodeWindow> push(SharedFrame frame);
  const SlidingWindowStats& stats() const { return stats_; }
  // Forgets the frames held (the next push starts afresh, counted as a start).
  void reset();

 private:
  void restart(RestartReason reason);
  std::array<SharedFrame, 4> recent_;  // the run's last four frames, recent_[run_ % 4] next
  uint64_t run_ = 0;                   // consecutive frames in the current run
  RestartReason run_reason_ = RestartReason::kStart;
  SlidingWindowStats stats_;
};

}  // namespace fringe::decode
