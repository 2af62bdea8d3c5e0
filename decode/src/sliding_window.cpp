// Sliding-window framing; see sliding_window.h.
#include "fringe/decode/sliding_window.h"

namespace fringe::decode {

void SlidingWindow::reset() {
  for (auto& f : recent_) f.reset();
  run_ = 0;
  run_reason_ = RestartReason::kStart;
}

void SlidingWindow::restart(RestartReason reason) {
  for (auto& f : recent_) f.reset();
  run_ = 0;
  run_reason_ = reason;
  if (reason == RestartReason::kSequenceGap) ++stats_.restarts_gap;
  if (reason == RestartReason::kPatternMismatch) ++stats_.restarts_pattern;
}

std::optional<DecodeWindow> SlidingWindow::push(SharedFrame frame) {
  ++stats_.frames;
  const FrameInfo& info = frame->info;
  if (info.pattern_index < 0 || info.pattern_count != 3 ||
      info.pattern_index >= info.pattern_count) {
    ++stats_.unknown_pattern;
    if (run_ > 0) restart(RestartReason::kUnknownPattern);
    return std::nullopt;
  }
  if (run_ > 0) {
    const FrameInfo& last = recent_[(run_ - 1) % 4]->info;
    if (info.sequence != last.sequence + 1) {
      restart(RestartReason::kSequenceGap);
    } else if (info.pattern_index != (last.pattern_index + 1) % 3) {
      restart(RestartReason::kPatternMismatch);
    }
  }
  recent_[run_ % 4] = frame;
  ++run_;
  if (run_ < 3) {
    switch (run_reason_) {
      case RestartReason::kStart:
      case RestartReason::kUnknownPattern:
        ++stats_.filling_after_start;
        break;
      case RestartReason::kSequenceGap:
        ++stats_.filling_after_gap;
        break;
      case RestartReason::kPatternMismatch:
        ++stats_.filling_after_pattern;
        break;
    }
    return std::nullopt;
  }
  DecodeWindow window;
  for (uint64_t k = 0; k < 3; ++k) {
    const SharedFrame& f = recent_[(run_ - 1 - k) % 4];
    window.by_pattern[std::size_t(f->info.pattern_index)] = f;
  }
  window.newest = frame;
  if (run_ >= 4) window.cycle_before = recent_[(run_ - 4) % 4];
  window.sequence = info.sequence;
  window.timestamp = info.timestamp;
  ++stats_.windows;
  return window;
}

}  // namespace fringe::decode
