// See frame_matcher.h.
#include "fringe/sync/frame_matcher.h"

#include <cmath>

namespace fringe::sync {
namespace {

constexpr int kMaxRun = 256;  // longest run of flips of one pattern followed (hold is at most 64)

}  // namespace

std::vector<std::string> MatchOptions::check() const {
  std::vector<std::string> errors;
  if (!std::isfinite(latency_s) || std::fabs(latency_s) > 1.0) {
    errors.push_back("the display-to-camera latency must be within +-1 s");
  }
  // A nonzero exposure under 10 us, or an uncertainty under 1 us, is a value scaled wrongly,
  // not a camera's or a clock's.
  if (!std::isfinite(exposure_s) || exposure_s < 0 || exposure_s > 1.0 ||
      (exposure_s > 0 && exposure_s < 10e-6)) {
    errors.push_back("the exposure must be 0 (an instant) or 10 us to 1 s");
  }
  if (!std::isfinite(timing_sigma_s) || timing_sigma_s < 1e-6 || timing_sigma_s > 0.1) {
    errors.push_back("the timing uncertainty must be 1 us to 100 ms");
  }
  if (!(min_confidence > 0.5 && min_confidence < 1.0)) {
    errors.push_back("the minimum confidence must be between 0.5 and 1 (exclusive)");
  }
  return errors;
}

const char* matchStatusName(MatchStatus status) {
  switch (status) {
    case MatchStatus::kAssigned:
      return "assigned";
    case MatchStatus::kMixed:
      return "mixed";
    case MatchStatus::kUncertain:
      return "uncertain";
    case MatchStatus::kDuplicate:
      return "duplicate";
    case MatchStatus::kPending:
      return "pending";
    case MatchStatus::kNoProjectorData:
      return "no projector data";
  }
  return "?";
}

double marginConfidence(double margin_s, double sigma_s) {
  return 0.5 * std::erfc(-margin_s / (sigma_s * std::sqrt(2.0)));
}

Result<FrameMatcher> FrameMatcher::create(const MatchOptions& options) {
  const auto errors = options.check();
  if (!errors.empty()) return invalidArgument("frame matching: " + joinProblems(errors));
  return FrameMatcher(options);
}

PatternMatch FrameMatcher::match(const FlipTimeline& flips, MonotonicTime camera_time) {
  using std::chrono::duration;
  using std::chrono::nanoseconds;
  PatternMatch m;
  const auto latency =
      std::chrono::duration_cast<nanoseconds>(duration<double>(options_.latency_s));
  const auto exposure =
      std::chrono::duration_cast<nanoseconds>(duration<double>(options_.exposure_s));
  // In flip-time terms: the exposure covers [start, end] shifted back by the latency.
  const MonotonicTime start = camera_time - latency;
  const MonotonicTime end = start + exposure;
  auto shown = flips.onScreenAt(start);
  if (!shown) return m;  // kNoProjectorData
  // A pattern held over several vsyncs (--hold) is flipped to itself: its run of flips is one
  // interval on screen, from the run's first flip to the next flip of another pattern.
  for (int k = 0; k < kMaxRun; ++k) {
    if (shown->frame == 0) break;
    const auto before = flips.at(shown->frame - 1);
    if (!before || before->pattern != shown->pattern) break;
    shown = before;
  }
  m.projector_frame = shown->frame;
  m.pattern = shown->pattern;
  m.margin_before_s = duration<double>(start - shown->time).count();
  auto next = flips.at(shown->frame + 1);
  for (int k = 0; next && next->pattern == shown->pattern && k < kMaxRun; ++k) {
    next = flips.at(next->frame + 1);
  }
  if (!next) {
    m.status = MatchStatus::kPending;
    return m;
  }
  m.margin_after_s = duration<double>(next->time - end).count();
  m.confidence = marginConfidence(m.margin_before_s, options_.timing_sigma_s) *
                 marginConfidence(m.margin_after_s, options_.timing_sigma_s);
  if (m.margin_after_s < 0) {
    m.status = MatchStatus::kMixed;
  } else if (m.confidence < options_.min_confidence) {
    m.status = MatchStatus::kUncertain;
  } else if (have_last_ && last_projector_frame_ == shown->frame) {
    m.status = MatchStatus::kDuplicate;
  } else {
    m.status = MatchStatus::kAssigned;
  }
  // Only assigned frames move the duplicate reference: an uncertain frame followed by a clean
  // one of the same projector frame is a duplicate of nothing decoded.
  if (m.status != MatchStatus::kAssigned) return m;
  have_last_ = true;
  last_projector_frame_ = shown->frame;
  return m;
}

}  // namespace fringe::sync
