// The tracked method's link between windows; see order_chain.h.
#include "order_chain.h"

#include <algorithm>

namespace fringe::pipeline {

OrderChain::OrderChain(int width, int height) {
  for (auto& slot : slots_) slot.reset(width, height);
}

void OrderChain::waitFor(std::unique_lock<std::mutex>& lock, uint64_t index) {
  published_cv_.wait(lock, [&] { return published_ >= index; });
}

ImageView<const float> OrderChain::previous(uint64_t index, uint64_t sequence) {
  std::unique_lock<std::mutex> lock(mutex_);
  waitFor(lock, index);
  if (index == 0) return {};
  const std::size_t slot = std::size_t((index - 1) % 2);
  if (!slot_has_[slot] || slot_sequence_[slot] + 1 != sequence) return {};
  return slots_[slot].cview();  // nobody writes it before this window publishes
}

void OrderChain::publish(uint64_t index, uint64_t sequence, ImageView<const float> coordinate) {
  std::unique_lock<std::mutex> lock(mutex_);
  waitFor(lock, index);
  const std::size_t slot = std::size_t(index % 2);
  Image<float>& out = slots_[slot];
  const bool fits = !coordinate.empty() && coordinate.width() == out.width() &&
                    coordinate.height() == out.height();
  if (fits) {
    lock.unlock();  // the slot is this window's alone until it publishes
    for (int y = 0; y < coordinate.height(); ++y)
      std::copy_n(coordinate.row(y), coordinate.width(), out.row(y));
    lock.lock();
  }
  slot_has_[slot] = fits;
  slot_sequence_[slot] = sequence;
  published_ = index + 1;
  published_cv_.notify_all();
}

}  // namespace fringe::pipeline
