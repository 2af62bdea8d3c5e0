// See flip_timeline.h.
#include "fringe/sync/flip_timeline.h"

#include <algorithm>

namespace fringe::sync {

FlipTimeline::FlipTimeline(std::size_t capacity) : ring_(std::max<std::size_t>(1, capacity)) {}

void FlipTimeline::publish(const ProjectorFlip& flip) {
  std::lock_guard<std::mutex> lock(mutex_);
  ring_[published_ % ring_.size()] = flip;
  ++published_;
}

uint64_t FlipTimeline::published() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return published_;
}

std::optional<ProjectorFlip> FlipTimeline::latest() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (published_ == 0) return std::nullopt;
  return ring_[(published_ - 1) % ring_.size()];
}

template <typename Before>
uint64_t FlipTimeline::firstHeldFailing(const Before& before) const {
  // Held entries are in frame (and time) order: binary search over the ring's logical order.
  uint64_t lo = published_ - std::min<uint64_t>(published_, ring_.size()), hi = published_;
  while (lo < hi) {
    const uint64_t mid = lo + (hi - lo) / 2;
    if (before(ring_[mid % ring_.size()]))
      lo = mid + 1;
    else
      hi = mid;
  }
  return lo;
}

std::optional<ProjectorFlip> FlipTimeline::at(uint64_t frame) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const uint64_t i = firstHeldFailing([&](const ProjectorFlip& f) { return f.frame < frame; });
  if (i < published_ && ring_[i % ring_.size()].frame == frame) return ring_[i % ring_.size()];
  return std::nullopt;
}

std::optional<ProjectorFlip> FlipTimeline::onScreenAt(MonotonicTime time) const {
  std::lock_guard<std::mutex> lock(mutex_);
  // The first held flip later than `time`; the one before it was on screen.
  const uint64_t i = firstHeldFailing([&](const ProjectorFlip& f) { return f.time <= time; });
  const uint64_t first = published_ - std::min<uint64_t>(published_, ring_.size());
  if (i == first) return std::nullopt;  // before anything held
  return ring_[(i - 1) % ring_.size()];
}

uint64_t FlipTimeline::readSince(uint64_t from_frame, std::vector<ProjectorFlip>& out) const {
  out.clear();
  std::lock_guard<std::mutex> lock(mutex_);
  const uint64_t held = std::min<uint64_t>(published_, ring_.size());
  const uint64_t first = published_ - held;
  const uint64_t oldest = held ? ring_[first % ring_.size()].frame : from_frame;
  for (uint64_t i = first; i < published_ && out.size() < out.capacity(); ++i) {
    const ProjectorFlip& f = ring_[i % ring_.size()];
    if (f.frame >= from_frame) out.push_back(f);
  }
  return oldest;
}

}  // namespace fringe::sync
