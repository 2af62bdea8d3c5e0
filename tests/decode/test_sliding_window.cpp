// The sliding window on its own: which frames form windows, in which order, and how every
// frame is accounted for when frames go missing, repeat or carry the wrong pattern.
#include <gtest/gtest.h>

#include "fringe/decode/sliding_window.h"

namespace fringe::decode {
namespace {

struct Feed {
  FramePool pool = makeFramePool(16, 4, 2, 8);
  SlidingWindow window;
  std::optional<DecodeWindow> push(uint64_t sequence, int pattern) {
    auto h = pool.acquire();
    (*h)->info.sequence = sequence;
    (*h)->info.pattern_index = pattern;
    (*h)->info.pattern_count = 3;
    return window.push(std::move(*h).share());
  }
};

TEST(SlidingWindow, EveryFrameAfterTheSecondCompletesAWindowInPatternOrder) {
  Feed f;
  EXPECT_FALSE(f.push(10, 1));
  EXPECT_FALSE(f.push(11, 2));
  auto w = f.push(12, 0);
  ASSERT_TRUE(w);
  EXPECT_EQ(w->sequence, 12u);
  EXPECT_EQ(w->by_pattern[0]->info.sequence, 12u);
  EXPECT_EQ(w->by_pattern[1]->info.sequence, 10u);
  EXPECT_EQ(w->by_pattern[2]->info.sequence, 11u);
  EXPECT_FALSE(w->cycle_before) << "no frame one cycle back yet";
  auto w2 = f.push(13, 1);
  ASSERT_TRUE(w2);
  ASSERT_TRUE(w2->cycle_before);
  EXPECT_EQ(w2->cycle_before->info.sequence, 10u);
  EXPECT_EQ(w2->by_pattern[1]->info.sequence, 13u);
  const auto& s = f.window.stats();
  EXPECT_EQ(s.frames, 4u);
  EXPECT_EQ(s.windows, 2u);
  EXPECT_EQ(s.filling_after_start, 2u);
}

TEST(SlidingWindow, GapsRepeatsWrongAndUnknownPatternsRestartAndAreCounted) {
  Feed f;
  for (uint64_t s = 0; s < 5; ++s) f.push(s, int(s % 3));  // 3 windows
  EXPECT_FALSE(f.push(6, 0));                              // gap (5 lost)
  EXPECT_FALSE(f.push(6, 0));                              // repeat: gap
  EXPECT_FALSE(f.push(7, 2));                              // wrong pattern
  EXPECT_FALSE(f.push(8, -1));                             // unknown
  EXPECT_FALSE(f.push(9, 0));
  EXPECT_FALSE(f.push(10, 1));
  EXPECT_TRUE(f.push(11, 2));
  const auto& s = f.window.stats();
  EXPECT_EQ(s.restarts_gap, 2u);
  EXPECT_EQ(s.restarts_pattern, 1u);
  EXPECT_EQ(s.unknown_pattern, 1u);
  EXPECT_EQ(s.windows, 4u);
  EXPECT_EQ(s.frames, s.windows + s.fillingTotal() + s.unknown_pattern);
  f.window.reset();
  EXPECT_EQ(f.pool.available(), f.pool.size()) << "a reset window holds no frames";
}

}  // namespace
}  // namespace fringe::decode
