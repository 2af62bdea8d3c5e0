// The camera layer's sequence numbers from a driver's 32-bit counter (capture/src/
// driver_sequence.h): strictly increasing, jumps counted as lost frames, repeats renumbered.
#include <gtest/gtest.h>

#include <vector>

#include "driver_sequence.h"

namespace fringe::capture::internal {
namespace {

std::vector<uint64_t> feed(DriverSequence& s, const std::vector<uint32_t>& counters,
                           SequenceCounts& counts) {
  std::vector<uint64_t> out;
  for (uint32_t c : counters) out.push_back(s.next(c, &counts));
  return out;
}

TEST(DriverSequence, ConsecutiveNumbersPassThrough) {
  DriverSequence s;
  SequenceCounts counts;
  EXPECT_EQ(feed(s, {0, 1, 2, 3}, counts), (std::vector<uint64_t>{0, 1, 2, 3}));
  EXPECT_EQ(counts.gaps, 0u);
  EXPECT_EQ(counts.missing, 0u);
  EXPECT_EQ(counts.repeated, 0u);
}

TEST(DriverSequence, AJumpIsCountedAsLostFrames) {
  DriverSequence s;
  SequenceCounts counts;
  EXPECT_EQ(feed(s, {5, 6, 9, 10, 14}, counts), (std::vector<uint64_t>{5, 6, 9, 10, 14}));
  EXPECT_EQ(counts.gaps, 2u);
  EXPECT_EQ(counts.missing, 5u);
  EXPECT_EQ(counts.repeated, 0u);
}

// vivid on Debian's 6.1.0-59 under TCG: the first two buffers of a stream both carry 0.
TEST(DriverSequence, ARepeatedNumberAtStreamStartIsRenumberedNotAGap) {
  DriverSequence s;
  SequenceCounts counts;
  const auto out = feed(s, {0, 0, 1, 2, 3}, counts);
  EXPECT_EQ(out, (std::vector<uint64_t>{0, 1, 2, 3, 4}));
  EXPECT_EQ(counts.repeated, 1u);
  EXPECT_EQ(counts.gaps, 0u);
  EXPECT_EQ(counts.missing, 0u);
  // frames + missing = the span of the numbers handed out, whatever the driver did.
  EXPECT_EQ(out.back() - out.front() + 1, out.size() + counts.missing);
}

TEST(DriverSequence, ARepeatThenADropKeepsTheSpanExact) {
  DriverSequence s;
  SequenceCounts counts;
  const auto out = feed(s, {0, 0, 1, 4, 5, 5, 6, 8}, counts);
  for (std::size_t i = 1; i < out.size(); ++i) EXPECT_GT(out[i], out[i - 1]) << i;
  EXPECT_EQ(counts.repeated, 2u);
  EXPECT_EQ(counts.gaps, 2u);
  EXPECT_EQ(counts.missing, 3u);
  EXPECT_EQ(out.back() - out.front() + 1, out.size() + counts.missing);
}

TEST(DriverSequence, AnOlderNumberIsRenumberedToo) {
  DriverSequence s;
  SequenceCounts counts;
  EXPECT_EQ(feed(s, {10, 11, 7, 8}, counts), (std::vector<uint64_t>{10, 11, 12, 13}));
  EXPECT_EQ(counts.repeated, 1u);
  EXPECT_EQ(counts.missing, 0u);
}

TEST(DriverSequence, TheCounterWrapsInto64Bits) {
  DriverSequence s;
  SequenceCounts counts;
  const auto out = feed(s, {0xfffffffeu, 0xffffffffu, 0u, 1u}, counts);
  EXPECT_EQ(out,
            (std::vector<uint64_t>{0xfffffffeull, 0xffffffffull, 0x100000000ull, 0x100000001ull}));
  EXPECT_EQ(counts.repeated, 0u);
  EXPECT_EQ(counts.gaps, 0u);
}

TEST(DriverSequence, ARestartedDriverContinuesAfterTheOutage) {
  DriverSequence s;
  SequenceCounts counts;
  feed(s, {0, 1, 2}, counts);
  s.restartAfter(30);  // the device came back after 30 frames' worth of time
  EXPECT_EQ(s.next(0, &counts), 33u);
  EXPECT_EQ(s.next(1, &counts), 34u);
  EXPECT_EQ(counts.gaps, 1u);
  EXPECT_EQ(counts.missing, 30u);
  EXPECT_EQ(counts.repeated, 0u);
}

}  // namespace
}  // namespace fringe::capture::internal
