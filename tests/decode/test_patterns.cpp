// Pattern generation: decoding the generated patterns gives the projector coordinate, gamma
// pre-compensation cancels a projector's gamma, and options are validated.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "fringe/decode/pattern_set.h"
#include "fringe/decode/patterns.h"
#include "fringe/decode/wrapped_phase.h"
#include "test_support.h"

namespace fringe::decode {
namespace {

TEST(Patterns, DecodeToTheProjectorCoordinate) {
  for (const auto orientation : {FringeOrientation::kVertical, FringeOrientation::kHorizontal}) {
    PatternOptions o;
    o.width = 96;
    o.height = 64;
    o.period = 16;
    o.orientation = orientation;
    auto patterns = generateThreePhasePatterns8(o);
    ASSERT_TRUE(patterns);
    Image<float> phase(o.width, o.height), modulation(o.width, o.height);
    Image<uint8_t> texture(o.width, o.height), state(o.width, o.height);
    wrapPhaseReference({(*patterns)[0].cview(), (*patterns)[1].cview(), (*patterns)[2].cview()},
                       WrapParams{}, {phase.view(), modulation.view(), texture.view(), state.view()});
    for (int y = 0; y < o.height; y += 7) {
      for (int x = 0; x < o.width; x += 5) {
        const double u = orientation == FringeOrientation::kVertical ? x : y;
        const float expected = test::wrapPhase(float(-2.0 * std::numbers::pi * u / o.period));
        double d = std::fabs(phase.at(x, y) - expected);
        d = std::min(d, 2.0 * std::numbers::pi - d);
        EXPECT_LT(d, 0.01) << toString(orientation) << " at " << x << "," << y;
      }
    }
  }
}

TEST(Patterns, MarkerStripesEverySpacingFringesLowerTheContrastThereOnly) {
  PatternSetSpec spec;
  spec.method = AbsoluteMethod::kTracked;
  spec.projector_width = 1280;
  spec.projector_height = 8;
  spec.period = 20.0;
  EXPECT_EQ(spec.markerFringes(), std::vector<int>{32});
  spec.marker_spacing = 17;
  // 32 mod 17 = 15, then every 17 fringes while a whole stripe fits in the 64.
  EXPECT_EQ(spec.markerFringes(), (std::vector<int>{15, 32, 49}));
  auto set = generatePatternSet(spec);
  ASSERT_TRUE(set);
  // Per fringe: the amplitude of the three steps (max - min over the fringe's columns).
  for (int fringe = 0; fringe < 64; ++fringe) {
    float lo = 1.0f, hi = 0.0f;
    for (int u = fringe * 20; u < fringe * 20 + 20; ++u) {
      for (const auto& frame : *set) {
        lo = std::min(lo, frame.at(u, 3));
        hi = std::max(hi, frame.at(u, 3));
      }
    }
    const bool stripe = fringe == 15 || fringe == 32 || fringe == 49;
    EXPECT_NEAR(hi - lo, stripe ? kMarkerContrast : 1.0, 0.02) << "fringe " << fringe;
  }
  for (const int bad : {1, 3, -2}) {
    spec.marker_spacing = bad;
    EXPECT_FALSE(spec.check().empty()) << bad;
  }
}

TEST(Patterns, MarkerFamiliesTakeTurnsInBandsOfRowsEachWithItsOwnStripes) {
  PatternSetSpec spec;
  spec.method = AbsoluteMethod::kTracked;
  spec.projector_width = 1280;
  spec.projector_height = 200;
  spec.period = 20.0;
  spec.marker_spacing = 17;
  spec.marker_families = 3;
  // Family j's stripes lie round(17 j / 3) fringes after family 0's: 15, 21 (+6), 26 (+11), mod 17.
  EXPECT_EQ(spec.markerFringes(0), (std::vector<int>{15, 32, 49}));
  EXPECT_EQ(spec.markerFringes(1), (std::vector<int>{4, 21, 38, 55}));
  EXPECT_EQ(spec.markerFringes(2), (std::vector<int>{9, 26, 43, 60}));
  auto set = generatePatternSet(spec);
  ASSERT_TRUE(set);
  // Rows 0..31 show family 0, 32..63 family 1, 64..95 family 2, 96.. family 0 again.
  for (const int y : {0, 31, 32, 63, 64, 95, 96, 130, 199}) {
    const int family = (y / kMarkerBandPixels) % 3;
    EXPECT_EQ(spec.markerFamilyAt(y), family);
    const std::vector<int> own = spec.markerFringes(family);
    for (int fringe = 0; fringe < 64; ++fringe) {
      float lo = 1.0f, hi = 0.0f;
      for (int u = fringe * 20; u < fringe * 20 + 20; ++u) {
        for (const auto& frame : *set) {
          lo = std::min(lo, frame.at(u, y));
          hi = std::max(hi, frame.at(u, y));
        }
      }
      const bool stripe = std::find(own.begin(), own.end(), fringe) != own.end();
      EXPECT_NEAR(hi - lo, stripe ? kMarkerContrast : 1.0, 0.02) << "row " << y << " fringe " << fringe;
    }
  }
  // One family is the set as before.
  spec.marker_families = 1;
  EXPECT_EQ(spec.markerFamilyAt(40), 0);
  EXPECT_TRUE(spec.check().empty());
  for (const auto& [families, spacing] : {std::pair{0, 17}, std::pair{5, 17}, std::pair{3, 5}, std::pair{2, 0}}) {
    spec.marker_families = families;
    spec.marker_spacing = spacing;
    EXPECT_FALSE(spec.check().empty()) << families << " families, spacing " << spacing;
  }
}

TEST(Patterns, GammaPreCompensationYieldsASinusoidThroughThatGamma) {
  PatternOptions o;
  o.gamma = 2.2;
  for (double x = 0.0; x < 64.0; x += 1.0) {
    for (int step = 0; step < 3; ++step) {
      const double emitted = std::pow(patternIntensity(o, step, x, 0.0), o.gamma);
      const double linear = 0.5 + 0.5 * std::cos(2.0 * std::numbers::pi * x / o.period -
                                                 (step - 1) * 2.0 * std::numbers::pi / 3.0);
      EXPECT_NEAR(emitted, linear, 1e-12);
    }
  }
}

TEST(Patterns, SixteenBitPatternsUseTheFullRange) {
  PatternOptions o;
  o.width = 64;
  o.height = 2;
  o.bit_depth = 16;
  auto patterns = generateThreePhasePatterns16(o);
  ASSERT_TRUE(patterns);
  uint16_t lo = 65535, hi = 0;
  for (std::size_t i = 0; i < (*patterns)[1].pixelCount(); ++i) {
    lo = std::min(lo, (*patterns)[1].data()[i]);
    hi = std::max(hi, (*patterns)[1].data()[i]);
  }
  EXPECT_GT(hi, 65000);
  EXPECT_LT(lo, 500);
}

TEST(Patterns, RejectsBadOptions) {
  PatternOptions o;
  o.period = 2.0;
  o.gamma = 0.0;
  o.width = 0;
  const auto problems = o.check();
  EXPECT_EQ(problems.size(), 3u);
  EXPECT_FALSE(generateThreePhasePatterns8(o));
}

}  // namespace
}  // namespace fringe::decode
