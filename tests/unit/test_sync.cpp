// The pattern sequence (which pattern at which projector frame) and the flip timeline the
// projector publishes to: lookups by frame and by time, the latest-N policy when a reader
// falls behind, and a reader thread running against the publisher.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "fringe/sync/flip_timeline.h"
#include "fringe/sync/pattern_sequence.h"

namespace fringe::sync {
namespace {

ProjectorFlip flipAt(uint64_t frame, int pattern, int64_t time_ns) {
  ProjectorFlip f;
  f.frame = frame;
  f.pattern = pattern;
  f.time = MonotonicTime(std::chrono::nanoseconds(time_ns));
  return f;
}

TEST(PatternSequence, CyclesThePatternsHoldingEachForItsFrames) {
  auto one = PatternSequence::create(3);
  ASSERT_TRUE(one);
  std::vector<int> got;
  for (uint64_t k = 0; k < 7; ++k) got.push_back(one->patternAt(k));
  EXPECT_EQ(got, (std::vector<int>{0, 1, 2, 0, 1, 2, 0}));
  auto held = PatternSequence::create(3, 2);
  ASSERT_TRUE(held);
  got.clear();
  for (uint64_t k = 0; k < 8; ++k) got.push_back(held->patternAt(k));
  EXPECT_EQ(got, (std::vector<int>{0, 0, 1, 1, 2, 2, 0, 0}));
  EXPECT_EQ(held->period(), 6u);
  // Far into a long session the sequence does not drift (no float arithmetic).
  EXPECT_EQ(held->patternAt(6ull * 1000000007ull + 5), 2);
  EXPECT_FALSE(PatternSequence::create(0));
  EXPECT_FALSE(PatternSequence::create(3, 0));
  EXPECT_FALSE(PatternSequence::create(3, 65));
  EXPECT_NE(PatternSequence::create(0).status().message().find("at least one pattern"),
            std::string::npos);
}

TEST(FlipTimeline, FindsFlipsByFrameAndByTime) {
  FlipTimeline timeline(8);
  EXPECT_FALSE(timeline.latest());
  EXPECT_FALSE(timeline.onScreenAt(MonotonicTime(std::chrono::nanoseconds(5))));
  // 60 Hz flips with one missed vsync between frames 3 and 4 (frame numbers count flips).
  const int64_t t[] = {1000, 17667, 34333, 51000, 84333, 101000};
  for (int k = 0; k < 6; ++k) timeline.publish(flipAt(uint64_t(k), k % 3, t[k]));
  EXPECT_EQ(timeline.published(), 6u);
  EXPECT_EQ(timeline.latest()->frame, 5u);
  EXPECT_EQ(timeline.at(4)->time.time_since_epoch().count(), 84333);
  EXPECT_FALSE(timeline.at(6));
  // What was on screen at a time: the last flip at or before it.
  auto onScreen = [&](int64_t ns) {
    return timeline.onScreenAt(MonotonicTime(std::chrono::nanoseconds(ns)));
  };
  EXPECT_FALSE(onScreen(999)) << "before the first flip";
  EXPECT_EQ(onScreen(1000)->frame, 0u);
  EXPECT_EQ(onScreen(60000)->frame, 3u) << "the missed vsync kept frame 3 on screen";
  EXPECT_EQ(onScreen(84332)->frame, 3u);
  EXPECT_EQ(onScreen(999999)->frame, 5u);
}

TEST(FlipTimeline, KeepsTheLatestNAndTellsALateReaderWhatItLost) {
  FlipTimeline timeline(4);
  for (int k = 0; k < 10; ++k) timeline.publish(flipAt(uint64_t(k), k % 3, 1000 * k));
  EXPECT_FALSE(timeline.at(5)) << "overwritten";
  EXPECT_EQ(timeline.at(6)->pattern, 0);
  std::vector<ProjectorFlip> out;
  out.reserve(16);
  // A reader that last saw frame 2 asks from 3: frames 3..5 are gone, 6..9 come back.
  EXPECT_EQ(timeline.readSince(3, out), 6u);
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(out.front().frame, 6u);
  EXPECT_EQ(out.back().frame, 9u);
  // Up to date: nothing new, nothing lost.
  EXPECT_EQ(timeline.readSince(10, out), 6u);
  EXPECT_TRUE(out.empty());
  // A reader's vector never grows past what it reserved.
  std::vector<ProjectorFlip> small;
  small.reserve(2);
  timeline.readSince(0, small);
  EXPECT_EQ(small.size(), 2u);
  EXPECT_EQ(small[0].frame, 6u);
  EXPECT_EQ(small.capacity(), 2u);
}

TEST(FlipTimeline, AReaderThreadSeesEveryFlipInOrderWhileThePublisherRuns) {
  FlipTimeline timeline(256);
  constexpr uint64_t kFlips = 200000;
  std::atomic<bool> done{false};
  uint64_t seen = 0, lost = 0, out_of_order = 0;
  std::thread reader([&] {
    std::vector<ProjectorFlip> out;
    out.reserve(64);
    uint64_t next = 0;
    while (next < kFlips) {
      // Read `done` first: an empty read after it means the publisher really has finished.
      const bool finished = done.load();
      const uint64_t oldest = timeline.readSince(next, out);
      if (oldest > next) {
        lost += oldest - next;
        next = oldest;
      }
      for (const ProjectorFlip& f : out) {
        out_of_order += f.frame != next || f.pattern != int(f.frame % 3);
        next = f.frame + 1;
        ++seen;
      }
      if (out.empty() && finished) break;
    }
  });
  for (uint64_t k = 0; k < kFlips; ++k) timeline.publish(flipAt(k, int(k % 3), int64_t(k)));
  done.store(true);
  reader.join();
  EXPECT_EQ(out_of_order, 0u);
  EXPECT_EQ(seen + lost, kFlips) << "every flip either read or counted as lost";
}

}  // namespace
}  // namespace fringe::sync
