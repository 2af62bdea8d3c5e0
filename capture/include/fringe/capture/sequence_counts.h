// What a live camera counts about its driver's frame counter (V4l2Stats, LibcameraStats).
// Frames leave a camera with strictly increasing sequence numbers; a jump means frames were
// lost. A driver that repeats a number (or goes back) is renumbered and counted here.
#pragma once

#include <cstdint>

namespace fringe::capture {

struct SequenceCounts {
  uint64_t gaps = 0;      // sequence jumps: frames lost in the driver or the camera
  uint64_t missing = 0;   // sequence numbers skipped in them
  uint64_t repeated = 0;  // buffers that carried the number before them again (or an older one)
};

}  // namespace fringe::capture
