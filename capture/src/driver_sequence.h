// What the V4L2 and libcamera sources share about camera frame counters: the 32-bit counter
// drivers give, extended to 64 bits across wraps, with the numbers it skipped counted; and the
// pattern a free-running camera's frame shows until sync/ knows better. Private to capture/
// (and its unit tests).
#pragma once

#include <cstdint>

#include "fringe/capture/sequence_counts.h"

namespace fringe::capture::internal {

// The camera layer's promise downstream: every frame it hands out has a sequence number
// strictly greater than the one before it, and a jump means that many frames were lost. Drivers
// do not always keep to that: vivid under emulation (Debian's 6.1.0-59, a guest that wakes
// early) fills two buffers at stream start that both carry sequence 0. Those are two distinct
// exposures, so the second one gets the next number, the driver's later numbers move up by one
// with it (no gap appears), and the repeat is counted.
class DriverSequence {
 public:
  // The 64-bit sequence of the frame carrying `counter`.
  uint64_t next(uint32_t counter, SequenceCounts* counts) {
    if (have_counter_ && counter < last_counter_ && last_counter_ - counter > 0x80000000u)
      high_ += 1ull << 32;
    uint64_t sequence = offset_ + (high_ | counter);
    if (have_sequence_ && sequence <= last_) {
      // A repeated (or older) driver number: the next one after the last, from here on.
      offset_ += last_ + 1 - sequence;
      sequence = last_ + 1;
      ++counts->repeated;
    } else if (have_sequence_ && sequence > last_ + 1) {
      ++counts->gaps;
      counts->missing += sequence - last_ - 1;
    }
    last_counter_ = counter;
    have_counter_ = true;
    have_sequence_ = true;
    last_ = sequence;
    return sequence;
  }
  // The driver counts from 0 again (a reopened device): its counter 0 becomes `lost` numbers
  // after the last frame, so the outage shows as a gap.
  void restartAfter(uint64_t lost) {
    offset_ = last_ + 1 + lost;
    high_ = 0;
    have_counter_ = false;
  }

 private:
  bool have_counter_ = false, have_sequence_ = false;
  uint32_t last_counter_ = 0;
  uint64_t high_ = 0, offset_ = 0, last_ = 0;
};

// Driver sequence s shows pattern ((s - first) / frames_per_pattern) mod count; -1 before the
// cycle starts and for the repeats within one pattern's dwell.
inline int freeRunPattern(uint64_t sequence, int frames_per_pattern, int first_phase_frame,
                          int pattern_count) {
  if (sequence < uint64_t(first_phase_frame)) return -1;
  const uint64_t from_first = sequence - uint64_t(first_phase_frame);
  if (from_first % uint64_t(frames_per_pattern) != 0) return -1;
  return int((from_first / uint64_t(frames_per_pattern)) % uint64_t(pattern_count));
}

}  // namespace fringe::capture::internal
