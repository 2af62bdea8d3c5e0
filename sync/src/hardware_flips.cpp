// See hardware_flips.h.
#include "fringe/sync/hardware_flips.h"

#include <cmath>

#include "fringe/sync/usb_link.h"

namespace fringe::sync {

HardwareFlipFuser::HardwareFlipFuser(const FlipTimeline& software, FlipTimeline& hardware,
                                     double display_period_s)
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
  const ProjectorFlip* best = nullptr;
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
  ProjectorFlip flip;
  flip.frame = published_++;
  flip.pattern = pattern;
  flip.time = edge;
  flip.missed = false;
  (void)sequence;
  hardware_.publish(flip);
}

HardwareFlipPump::HardwareFlipPump(UsbSyncLink& link, const FlipTimeline& software,
                                   FlipTimeline& hardware, double display_period_s)
    : link_(link),
      fuser_(software, hardware, display_period_s),
      ripe_after_(int64_t(std::llround(display_period_s * 0.67e9))),
      thread_([this] { run(); }) {}

HardwareFlipPump::~HardwareFlipPump() {
  stop();
}

void HardwareFlipPump::stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

HardwareFlipFuser::Stats HardwareFlipPump::stats() const {
  HardwareFlipFuser::Stats s;
  s.edges = edges_.load();
  s.paired = paired_.load();
  s.held = held_.load();
  s.before_first_flip = before_first_flip_.load();
  return s;
}

void HardwareFlipPump::run() {
  // Both allocated once: a controller sends a few hundred edges a second at most, and edges
  // wait at most a period before they are paired.
  std::vector<SyncEvent> events, waiting;
  events.reserve(256);
  waiting.reserve(256);
  while (!stop_.load()) {
    link_.readEvents(events, 256, std::chrono::milliseconds(5));
    for (const auto& e : events) {
      if (e.kind == SyncEventKind::kVsync) waiting.push_back(e);
    }
    const auto ripe = monotonicNow() - ripe_after_;
    std::size_t n = 0;
    while (n < waiting.size() && waiting[n].host_time <= ripe) {
      fuser_.onEdge(waiting[n].sequence, waiting[n].host_time);
      ++n;
    }
    waiting.erase(waiting.begin(), waiting.begin() + std::ptrdiff_t(n));
    const auto s = fuser_.stats();
    edges_.store(s.edges);
    paired_.store(s.paired);
    held_.store(s.held);
    before_first_flip_.store(s.before_first_flip);
  }
}

}  // namespace fringe::sync
