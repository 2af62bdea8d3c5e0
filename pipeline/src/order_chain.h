// The tracked method's link between windows decoded on several worker threads (internal to the
// pipeline; decode/order_track.h says what is passed and why).
//
// Windows are numbered densely by the framer and popped in order from the work queue, so when
// the worker holding window n waits for window n - 1, that window is already held by another
// worker that is running: the wait always ends. Every window publishes exactly once (an empty
// view when it gave no coordinates, was dropped or failed), in window order: publish(n) waits
// for n - 1 as well. Two slots suffice: slot n % 2 last held window n - 2, whose only reader
// (window n - 1) has published before window n may write it.
//
// Buffers: both slots are allocated at construction; publish copies into them (no allocation).
#pragma once

#include <array>
#include <condition_variable>
#include <cstdint>
#include <mutex>

#include "fringe/core/image.h"
#include "fringe/decode/order_track.h"

namespace fringe::pipeline {

class OrderChain {
 public:
  OrderChain(int width, int height);
  // Window `index` (whose newest frame has `sequence`): waits until window index - 1 has
  // published, then returns its coordinates if it had any and came from the frame just before
  // (sequence - 1); else an empty view.
  ImageView<const float> previous(uint64_t index, uint64_t sequence);
  // Window `index` publishes (waits for index - 1 first). An empty view: no coordinates.
  void publish(uint64_t index, uint64_t sequence, ImageView<const float> coordinate);

 private:
  void waitFor(std::unique_lock<std::mutex>& lock, uint64_t index);
  std::mutex mutex_;
  std::condition_variable published_cv_;
  uint64_t published_ = 0;  // windows 0 .. published_ - 1 have published
  std::array<Image<float>, 2> slots_;
  std::array<uint64_t, 2> slot_sequence_{};
  std::array<bool, 2> slot_has_{};
};

// One worker's view of the chain for the window it decodes (decode::OrderTrackLink). The
// decoder publishes exactly once per decode(); a window that never reaches the decoder (no
// depth buffer) publishes an empty view itself.
class OrderChainLink final : public decode::OrderTrackLink {
 public:
  explicit OrderChainLink(OrderChain& chain) : chain_(chain) {}
  void begin(uint64_t index, uint64_t sequence) {
    index_ = index;
    sequence_ = sequence;
  }
  ImageView<const float> previous() override { return chain_.previous(index_, sequence_); }
  void publish(ImageView<const float> coordinate) override {
    chain_.publish(index_, sequence_, coordinate);
  }

 private:
  OrderChain& chain_;
  uint64_t index_ = 0, sequence_ = 0;
};

}  // namespace fringe::pipeline
