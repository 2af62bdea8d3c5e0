// Which pattern the projector shows at each of its display frames: the patterns in order,
// cycling, each held for `hold` consecutive vsyncs (1: a new pattern every vsync; 2: a camera
// at half the display's rate sees each pattern for a whole frame of its own).
#pragma once

#include <cstdint>

#include "fringe/core/result.h"

namespace fringe::sync {

class PatternSequence {
 public:
  // Errors: fewer than one pattern, hold outside 1..64.
  static Result<PatternSequence> create(int pattern_count, int hold = 1);
  int patternAt(uint64_t projector_frame) const {
    return int((projector_frame / uint64_t(hold_)) % uint64_t(count_));
  }
  // The display frames of one full cycle of the patterns.
  uint64_t period() const { return uint64_t(count_) * uint64_t(hold_); }
  int count() const { return count_; }
  int hold() const { return hold_; }

 private:
  PatternSequence(int count, int hold) : count_(count), hold_(hold) {}
  int count_ = 1, hold_ = 1;
};

}  // namespace fringe::sync
