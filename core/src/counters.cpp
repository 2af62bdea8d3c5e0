#include "fringe/core/counters.h"

namespace fringe {

const char* toString(DropReason reason) {
  switch (reason) {
    case DropReason::kRingFull:
      return "ring_full";
    case DropReason::kPoolExhausted:
      return "pool_exhausted";
    case DropReason::kSequenceGap:
      return "sequence_gap";
    case DropReason::kPatternMismatch:
      return "pattern_mismatch";
    case DropReason::kUnknownPattern:
      return "unknown_pattern";
    case DropReason::kDecodeFailed:
      return "decode_failed";
    case DropReason::kQueueFull:
      return "queue_full";
    case DropReason::kShutdown:
      return "shutdown";
    case DropReason::kCount:
      break;
  }
  return "?";
}

}  // namespace fringe
