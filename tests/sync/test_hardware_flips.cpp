// Hardware-timed flips: VSYNC edges paired with the projector loop's flips, a missed flip
// held, edges before the loop started dropped; then frames matched against the result; and
// the timeline assigner when the flips stop coming.
#include <gtest/gtest.h>

#include "fringe/sync/frame_matcher.h"
#include "fringe/sync/hardware_flips.h"
#include "fringe/pipeline/timeline_assigner.h"

namespace fringe::pipeline {
namespace {

MonotonicTime ms(double v) {
  return MonotonicTime(std::chrono::nanoseconds(int64_t(v * 1e6)));
}

TEST(HardwareFlipFuser, PairsEdgesWithTheLoopsFlipsAndHoldsAMissedOne) {
  sync::FlipTimeline software(64), hardware(64);
  const double period = 1000.0 / 60;
  // Edges every period from t = 100 ms. The loop starts at edge 2; its flips are known done
  // 1.2 ms after their edge, except that it missed edge 6 (flip 4 came one period late).
  uint64_t flip = 0;
  for (int e = 2; e < 12; ++e) {
    if (e == 6) continue;
    software.publish({flip, int(flip % 3), ms(100 + e * period + 1.2), false});
    ++flip;
  }
  sync::HardwareFlipFuser fuser(software, hardware, period * 1e-3);
  for (int e = 0; e < 12; ++e) fuser.onEdge(uint64_t(e), ms(100 + e * period));
  const auto s = fuser.stats();
  EXPECT_EQ(s.edges, 12u);
  EXPECT_EQ(s.before_first_flip, 2u);
  EXPECT_EQ(s.held, 1u);
  EXPECT_EQ(s.paired, 9u);
  ASSERT_EQ(hardware.published(), 9u);
  // The published flips carry the edges' times and the loop's patterns.
  std::vector<int> patterns;
  for (uint64_t k = 0; k < 9; ++k) {
    const auto f = hardware.at(k);
    ASSERT_TRUE(f);
    patterns.push_back(f->pattern);
  }
  EXPECT_EQ(patterns, (std::vector<int>{0, 1, 2, 0, 1, 2, 0, 1, 2}));
  EXPECT_EQ(hardware.at(0)->time, ms(100 + 2 * period));
  EXPECT_EQ(hardware.at(4)->time, ms(100 + 7 * period)) << "edge 6 held pattern 0 on screen";
  // A camera frame exposed during edge 6's period sees pattern 0 again: a duplicate.
  sync::MatchOptions o;
  o.exposure_s = 0.004;
  o.timing_sigma_s = 0.1e-3;
  auto matcher = sync::FrameMatcher::create(o);
  ASSERT_TRUE(matcher);
  EXPECT_EQ(matcher->match(hardware, ms(100 + 5 * period + 5)).assignedPattern(), 0);
  EXPECT_EQ(matcher->match(hardware, ms(100 + 6 * period + 5)).status,
            sync::MatchStatus::kDuplicate);
  EXPECT_EQ(matcher->match(hardware, ms(100 + 7 * period + 5)).assignedPattern(), 1);
}

// The projector stops flipping (a stalled loop, an unplugged controller): the first frame
// waits its max_wait for the flip after it, the ones after it do not hold the framer up.
TEST(TimelineAssigner, AStoppedTimelineCostsOneWaitNotOnePerFrame) {
  sync::FlipTimeline timeline(64);
  const double period = 1000.0 / 60;
  for (uint64_t k = 0; k < 5; ++k)
    timeline.publish({k, int(k % 3), ms(100 + double(k) * period), false});
  sync::MatchOptions o;
  o.exposure_s = 0.004;
  auto matcher = sync::FrameMatcher::create(o);
  ASSERT_TRUE(matcher);
  TimelineAssigner assigner(timeline, std::move(matcher.value()), std::chrono::milliseconds(30));
  Frame f = makeFrame(4, 4, 8);
  f.info.timestamp = ms(100 + 2 * period + 5);
  assigner.assign(f);
  EXPECT_EQ(f.info.pattern_index, 2);
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < 10; ++i) {
    f.info.timestamp = ms(100 + (6 + i) * period + 5);  // after the last flip: never resolved
    assigner.assign(f);
    EXPECT_EQ(f.info.pattern_index, -1);
  }
  const double elapsed_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GE(elapsed_ms, 30.0);
  EXPECT_LT(elapsed_ms, 30.0 + 10 * 5.0) << "one full wait, then about a millisecond a frame";
  const auto s = assigner.stats();
  EXPECT_EQ(s.timed_out, 10u);
  EXPECT_EQ(s.by_status[std::size_t(sync::MatchStatus::kAssigned)], 1u);
  // The timeline moves again: frames are matched again, with the full wait available.
  for (uint64_t k = 5; k < 20; ++k)
    timeline.publish({k, int(k % 3), ms(100 + double(k) * period), false});
  f.info.timestamp = ms(100 + 17 * period + 5);
  assigner.assign(f);
  f.info.timestamp = ms(100 + 18 * period + 5);
  assigner.assign(f);
  EXPECT_EQ(f.info.pattern_index, 0);
}

}  // namespace
}  // namespace fringe::pipeline
