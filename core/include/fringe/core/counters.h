// Per-edge frame accounting: how many items each pipeline edge produced and consumed, and how
// many it dropped, by reason. Every frame that enters the pipeline ends in exactly one of:
// consumed downstream, or dropped with a reason. Counters are updated by the stage that owns
// the edge and read by anyone (relaxed atomics: totals, not synchronisation).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

namespace fringe {

enum class DropReason : int {
  kRingFull,         // the decode stage fell behind the camera
  kPoolExhausted,    // no free buffer (consumers hold every one)
  kSequenceGap,      // a frame missing before this one: the sliding window restarted
  kPatternMismatch,  // the frame's pattern index does not follow the previous frame's
  kUnknownPattern,   // the frame's pattern is not known (never guessed)
  kDecodeFailed,     // the decoder refused the window (too dark, nothing in range)
  kQueueFull,        // a sink fell behind and its queue discarded the oldest item
  kShutdown,         // still in flight when the pipeline stopped
  kCount
};
const char* toString(DropReason reason);

struct EdgeCounters {
  std::atomic<uint64_t> produced{0};
  std::atomic<uint64_t> consumed{0};
  std::array<std::atomic<uint64_t>, std::size_t(DropReason::kCount)> dropped{};

  void produce(uint64_t n = 1) { produced.fetch_add(n, std::memory_order_relaxed); }
  void consume(uint64_t n = 1) { consumed.fetch_add(n, std::memory_order_relaxed); }
  void drop(DropReason reason, uint64_t n = 1) {
    dropped[std::size_t(reason)].fetch_add(n, std::memory_order_relaxed);
  }
  uint64_t droppedFor(DropReason reason) const {
    return dropped[std::size_t(reason)].load(std::memory_order_relaxed);
  }
  uint64_t droppedTotal() const {
    uint64_t total = 0;
    for (const auto& d : dropped) total += d.load(std::memory_order_relaxed);
    return total;
  }
};

}  // namespace fringe
