// What the V4L2 and libcamera sources share about camera frame counters: the 32-bit counter
// drivers give, extended to 64 bits across wraps, with the numbers it skipped counted; and the
// pattern a free-running camera's frame shows until sync/ knows better.
#pragma once

#include <cstdint>

namespace fringe::capture::internal {

class DriverSequence {
 public:
  // The 64-bit sequence of the frame carrying `counter`; a jump past the last one adds a gap
  // and the skipped numbers to the counts.
  uint64_t next(uint32_t counter, uint64_t* gaps, uint64_t* missing) {
    if (have_counter_ && counter < last_counter_ && last_counter_ - counter > 0x80000000u)
      high_ += 1ull << 32;
    last_counter_ = counter;
    have_counter_ = true;
    const uint64_t sequence = offset_ + (high_ | counter);
    if (have_sequence_ && sequence > last_ + 1) {
      ++*gaps;
      *missing += sequence - last_ - 1;
    }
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
