// See timeline_assigner.h.
#include "fringe/pipeline/timeline_assigner.h"

#include <thread>

namespace fringe::pipeline {

TimelineAssigner::TimelineAssigner(const sync::FlipTimeline& timeline, sync::FrameMatcher matcher,
                                   std::chrono::milliseconds max_wait)
    : timeline_(timeline), matcher_(std::move(matcher)), max_wait_(max_wait) {}

void TimelineAssigner::assign(Frame& frame) {
  const auto started = std::chrono::steady_clock::now();
  // While the timeline has stopped (the projector loop stalled, the controller unplugged), do
  // not wait a whole max_wait on every frame: after one timeout, only a millisecond each until
  // a frame finds its flip again.
  const auto wait = timeline_stalled_ ? std::chrono::milliseconds(1) : max_wait_;
  sync::PatternMatch m = matcher_.match(timeline_, frame.info.timestamp);
  while (m.status == sync::MatchStatus::kPending) {
    if (std::chrono::steady_clock::now() - started >= wait) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    m = matcher_.match(timeline_, frame.info.timestamp);
  }
  const double waited =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
  if (waited > longest_wait_ms_.load(std::memory_order_relaxed)) {
    longest_wait_ms_.store(waited, std::memory_order_relaxed);
  }
  timeline_stalled_ = m.status == sync::MatchStatus::kPending;
  if (m.status == sync::MatchStatus::kPending) {
    timed_out_.fetch_add(1, std::memory_order_relaxed);
    m.status = sync::MatchStatus::kNoProjectorData;
  }
  by_status_[std::size_t(m.status)].fetch_add(1, std::memory_order_relaxed);
  frame.info.pattern_index = m.assignedPattern();
}

uint64_t TimelineAssigner::Stats::total() const {
  uint64_t n = 0;
  for (uint64_t v : by_status) n += v;
  return n;
}

TimelineAssigner::Stats TimelineAssigner::stats() const {
  Stats s;
  for (std::size_t i = 0; i < s.by_status.size(); ++i) s.by_status[i] = by_status_[i].load();
  s.timed_out = timed_out_.load();
  s.longest_wait_ms = longest_wait_ms_.load();
  return s;
}

}  // namespace fringe::pipeline
