// The image self-check on synthetic three-phase frames with noise and slow motion, labelled the
// way a free-running camera count labels them: a slip (the projector repeated a pattern, or a
// camera frame vanished without a gap in the count) is excluded and realigned after exactly
// the configured number of frames; mixed and dark frames get no verdict; a one-off wrong label
// is excluded without realigning.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "fringe/decode/pattern_check.h"

namespace fringe::decode {
namespace {

constexpr int kW = 160, kH = 120;
constexpr double kPi = 3.14159265358979323846;

// Frame of pattern `pattern` at time step `t` (the fringes drift 0.05 rad a frame: motion).
// `mix`: a second pattern blended in with this weight (a frame exposed across a flip).
Frame render(int pattern, int t, std::mt19937& rng, int mix_with = -1, double mix = 0.0,
             bool dark = false, int bit_depth = 8) {
  Frame f = makeFrame(kW, kH, bit_depth);
  std::normal_distribution<double> noise(0.0, 0.01);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      const double a = 0.35 + 0.15 * std::sin(0.07 * x + 0.05 * y);  // albedo and shading
      const double b = dark ? 0.0 : 0.25 * (x > 10 ? 1.0 : 0.0);     // a shadowed strip
      const double phi = 2 * kPi * x / 18.0 + 0.2 * std::sin(0.1 * y) + 0.05 * t;
      double v = a + b * std::cos(phi + 2 * kPi * pattern / 3.0);
      if (mix_with >= 0) {
        v = (1 - mix) * v + mix * (a + b * std::cos(phi + 2 * kPi * mix_with / 3.0));
      }
      v = std::clamp(v + noise(rng), 0.0, 1.0);
      if (bit_depth == 8) {
        f.pixels8.data()[std::size_t(y) * kW + std::size_t(x)] = uint8_t(std::lround(v * 255));
      } else {
        f.pixels16.data()[std::size_t(y) * kW + std::size_t(x)] = uint16_t(std::lround(v * 65535));
      }
    }
  }
  f.info.pattern_count = 3;
  f.info.sequence = uint64_t(t);
  return f;
}

PatternSelfCheck checker(PatternCheckOptions o = {}) {
  auto c = PatternSelfCheck::create(kW, kH, o);
  EXPECT_TRUE(c) << c.status().message();
  return std::move(c.value());
}

TEST(PatternSelfCheck, ConfirmsACorrectSequence) {
  std::mt19937 rng(1);
  auto check = checker();
  for (int t = 0; t < 30; ++t) {
    Frame f = render(t % 3, t, rng);
    f.info.pattern_index = t % 3;
    const auto r = check.check(f);
    EXPECT_EQ(r.verdict, t < 3 ? CheckVerdict::kLearning : CheckVerdict::kConfirmed) << t;
    EXPECT_EQ(f.info.pattern_index, t % 3);
    if (t >= 3) {
      EXPECT_GT(r.correlation[std::size_t(t % 3)], 0.9) << t;
      EXPECT_LT(r.correlation[std::size_t((t + 1) % 3)], -0.3) << t;
    }
  }
  EXPECT_EQ(check.stats().confirmed, 27u);
  EXPECT_EQ(check.stats().excluded, 0u);
  EXPECT_EQ(check.stats().realignments, 0u);
}

// Content pattern for frame t when the projector repeated one pattern at `slip` (shift -1) or
// the camera lost a frame there without a gap in its count (shift +1).
int content(int t, int slip, int shift) {
  return ((t >= slip ? t + shift : t) % 3 + 3) % 3;
}

void runSlip(int shift, int realign_after) {
  std::mt19937 rng(2);
  PatternCheckOptions o;
  o.realign_after = realign_after;
  auto check = checker(o);
  const int slip = 10;
  std::vector<int> excluded;
  for (int t = 0; t < 40; ++t) {
    const int shown = content(t, slip, shift);
    Frame f = render(shown, t, rng);
    f.info.pattern_index = t % 3;  // the free-running count's label
    check.check(f);
    if (f.info.pattern_index < 0) {
      excluded.push_back(t);
    } else {
      EXPECT_EQ(f.info.pattern_index, shown) << "frame " << t << " carried on with a wrong pattern";
    }
  }
  // Exactly the frames before the shift was confirmed are excluded.
  std::vector<int> expected;
  for (int t = slip; t < slip + realign_after - 1; ++t) expected.push_back(t);
  EXPECT_EQ(excluded, expected);
  EXPECT_EQ(check.stats().realignments, 1u);
  EXPECT_EQ(check.offset(), (shift + 3) % 3);
}

TEST(PatternSelfCheck, RealignsAfterTheProjectorRepeatsAPattern) {
  runSlip(-1, 2);
}
TEST(PatternSelfCheck, RealignsAfterAFrameVanishesWithoutAGap) {
  runSlip(+1, 2);
}
TEST(PatternSelfCheck, RealignsAfterTheConfiguredNumberOfFrames) {
  runSlip(-1, 4);
}

TEST(PatternSelfCheck, MixedAndDarkFramesGetNoVerdict) {
  std::mt19937 rng(3);
  auto check = checker();
  for (int t = 0; t < 6; ++t) {
    Frame f = render(t % 3, t, rng);
    f.info.pattern_index = t % 3;
    check.check(f);
  }
  Frame mixed = render(0, 6, rng, /*mix_with=*/1, 0.5);
  mixed.info.pattern_index = 0;
  const auto m = check.check(mixed);
  EXPECT_EQ(m.verdict, CheckVerdict::kUnclear);
  // Half of each: about cos(60 deg) with both (less the fringes' drift since the references).
  EXPECT_NEAR(m.correlation[0], 0.5, 0.3);
  EXPECT_NEAR(m.correlation[1], 0.5, 0.3);
  EXPECT_LT(m.correlation[2], -0.5);
  EXPECT_EQ(mixed.info.pattern_index, 0) << "unclear frames keep their assignment by default";
  Frame dark = render(1, 7, rng, -1, 0, /*dark=*/true);
  dark.info.pattern_index = 1;
  EXPECT_EQ(check.check(dark).verdict, CheckVerdict::kUnclear);
  // With exclude_unclear, the same frames are dropped instead.
  PatternCheckOptions strict;
  strict.exclude_unclear = true;
  auto strict_check = checker(strict);
  for (int t = 0; t < 6; ++t) {
    Frame f = render(t % 3, t, rng);
    f.info.pattern_index = t % 3;
    strict_check.check(f);
  }
  Frame mixed2 = render(0, 6, rng, 1, 0.5);
  mixed2.info.pattern_index = 0;
  strict_check.check(mixed2);
  EXPECT_EQ(mixed2.info.pattern_index, -1);
  EXPECT_EQ(strict_check.stats().excluded, 1u);
}

TEST(PatternSelfCheck, AOneOffWrongLabelIsExcludedWithoutRealigning) {
  std::mt19937 rng(4);
  auto check = checker();
  for (int t = 0; t < 20; ++t) {
    Frame f = render(t % 3, t, rng, -1, 0, false, /*bit_depth=*/12);
    f.info.pattern_index = t == 9 ? (t + 1) % 3 : t % 3;
    check.check(f);
    if (t == 9) {
      EXPECT_EQ(f.info.pattern_index, -1);
    } else {
      EXPECT_EQ(f.info.pattern_index, t % 3) << t;
    }
  }
  EXPECT_EQ(check.stats().contradicted, 1u);
  EXPECT_EQ(check.stats().realignments, 0u);
  EXPECT_EQ(check.offset(), 0);
}

TEST(PatternSelfCheck, UnassignedFramesAndBadOptionsAreLeftAlone) {
  std::mt19937 rng(5);
  auto check = checker();
  Frame f = render(0, 0, rng);
  f.info.pattern_index = -1;
  EXPECT_EQ(check.check(f).verdict, CheckVerdict::kUnassigned);
  EXPECT_EQ(f.info.pattern_index, -1) << "never guessed";
  PatternCheckOptions bad;
  bad.step = 0;
  EXPECT_FALSE(PatternSelfCheck::create(kW, kH, bad));
  bad = {};
  bad.accept_correlation = 1.5;
  EXPECT_NE(PatternSelfCheck::create(kW, kH, bad).status().message().find("correlation"),
            std::string::npos);
}

}  // namespace
}  // namespace fringe::decode
