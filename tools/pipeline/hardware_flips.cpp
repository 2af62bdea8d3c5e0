// See hardware_flips.h.
#include "hardware_flips.h"

#include <cmath>

namespace fringe::pipeline {

HardwareFlipFuser::HardwareFlipFuser(const sync::FlipTimeline& software,
                                     sync::FlipTimeline& hardware, double display_period_s)
    : software_(software),
      hardware_(hardware),
      half_period_(int64_t(std::llround(display_period_s * 0.5e9))) {
  scratch_.reserve(64);
}

void HardwareFlipFuser::onEdge(uint64_t sequence, MonotonicTime edge) {
  ++stats_.edges;
  // The software flips not yet paired, near this edge.
  const uint64_t from = last_software_frame_ ? *last_software_frame_ + 1 : 0;
  software_.readSince(from, scratch_);
  const sync::ProjectorFlip* best = nullptr;
  for (const auto& f : scratch_) {
    const auto d = f.time > edge ? f.time - edge : edge - f.time;
    if (d > half_period_) continue;
    if (best == nullptr || d < (best->time > edge ? best->time - edge : edge - best->time)) {
      best = &f;
    }
  }
  int pattern;
  if (best != nullptr) {
    pattern = best->pattern;
    last_software_frame_ = best->frame;
    ++stats_.paired;
  } else if (last_pattern_ >= 0) {
    // The loop missed this vsync: the screen held its pattern, so the last flip on the
    // timeline simply lasts a period longer (the matcher then calls a second frame under it a
    // duplicate).
    ++stats_.held;
    return;
  } else {
    ++stats_.before_first_flip;
    return;
  }
  last_pattern_ = pattern;
  sync::ProjectorFlip flip;
  flip.frame = published_++;
  flip.pattern = pattern;
  flip.time = edge;
  flip.missed = false;
  (void)sequence;
  hardware_.publish(flip);
}

}  // namespace fringe::pipeline
