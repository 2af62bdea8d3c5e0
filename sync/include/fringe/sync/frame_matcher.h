// Frame <-> pattern matching by time: which pattern each camera frame saw, from the flips on the
// projector's timeline (software flip times, or hardware VSYNC edges put on the host clock by
// ClockSync) and the camera frame's timestamp.
//
// Model: the pattern of projector frame k is on screen, as the camera's clock sees it, from
// flip_k + latency to flip_{k+1} + latency; the camera integrates from its timestamp to
// timestamp + exposure. With the combined timing error taken as Gaussian (timing_sigma_s), the
// confidence that the exposure saw one pattern only is Phi(before / sigma) * Phi(after /
// sigma), where before/after are the margins between the exposure and the flips around it.
// A frame is assigned only when that confidence reaches min_confidence; every other frame is
// marked with the reason and keeps pattern -1, so the decoder never sees a guess. Consecutive
// flips of the same pattern (a pattern held for several vsyncs) count as one interval: the
// first of them is the frame's projector frame.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "fringe/core/clock.h"
#include "fringe/core/result.h"
#include "fringe/sync/flip_timeline.h"

namespace fringe::sync {

struct MatchOptions {
  // Display-to-camera latency: from a flip's recorded time to the moment the camera's
  // timestamps say the new pattern is seen (measured by `fringe calibrate latency`; it also
  // absorbs what the camera's timestamp marks: start of exposure, end of frame, arrival).
  double latency_s = 0.0;
  double exposure_s = 0.0;         // integration time; 0 = an instant
  double timing_sigma_s = 0.5e-3;  // flip time and camera time uncertainty, combined
  double min_confidence = 0.999;
  std::vector<std::string> check() const;
};

enum class MatchStatus {
  kAssigned,         // one pattern, with confidence >= min_confidence
  kMixed,            // the exposure spans a flip: it saw two patterns
  kUncertain,        // one pattern most likely, but too close to a flip to be sure
  kDuplicate,        // the same projector frame as the previous camera frame
  kPending,          // the flip after the exposure is not on the timeline yet: ask again later
  kNoProjectorData,  // the timeline no longer (or not yet) holds the flip before the exposure
};
const char* matchStatusName(MatchStatus status);

struct PatternMatch {
  MatchStatus status = MatchStatus::kNoProjectorData;
  int pattern = -1;              // on screen at the exposure's start; decode only assigned()
  uint64_t projector_frame = 0;  // the flip whose pattern was on screen at the exposure's start
  double confidence = 0.0;
  double margin_before_s = 0.0;  // exposure start - when the pattern appeared (negative: before)
  double margin_after_s = 0.0;   // when the next pattern appeared - exposure end
  bool assigned() const { return status == MatchStatus::kAssigned; }
  int assignedPattern() const { return assigned() ? pattern : -1; }
};

class FrameMatcher {
 public:
  static Result<FrameMatcher> create(const MatchOptions& options);

  // Matches one camera frame. Frames must come in capture order (the duplicate check compares
  // with the previous assigned frame). kPending does not advance that state: call again.
  PatternMatch match(const FlipTimeline& flips, MonotonicTime camera_time);

  // Forget the previous frame (after a camera restart or a sync loss).
  void reset() { have_last_ = false; }
  const MatchOptions& options() const { return options_; }

 private:
  explicit FrameMatcher(const MatchOptions& options) : options_(options) {}
  MatchOptions options_;
  bool have_last_ = false;
  uint64_t last_projector_frame_ = 0;
};

// The probability that a Gaussian error of sigma stays below `margin` (Phi(margin / sigma)).
double marginConfidence(double margin_s, double sigma_s);

}  // namespace fringe::sync
