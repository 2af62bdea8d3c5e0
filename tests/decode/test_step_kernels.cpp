// The depth-step test per row (decode/src/step_kernels.h): the definition flags the steps no
// smooth surface makes, and every SIMD target flags exactly the same steps.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "fringe/decode/simd.h"
#include "fringe/decode/types.h"
#include "step_kernels.h"

namespace fringe {
namespace {

using namespace decode;
using detail::StepRow;

constexpr uint8_t kU = pixel_state::kUnwrapped;

// Four rows (y - 1, y, y + 1, y + 2) of a sloped surface with holes, depth steps, brightness
// and amplitude jumps.
struct Rows {
  int width;
  std::vector<float> u[4], b[4];
  std::vector<uint8_t> texture[4], state[4];
  Rows(int w, std::mt19937& rng) : width(w) {
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    std::uniform_int_distribution<int> chance(0, 39);
    for (int r = 0; r < 4; ++r) {
      u[r].resize(std::size_t(w));
      b[r].resize(std::size_t(w));
      texture[r].resize(std::size_t(w));
      state[r].resize(std::size_t(w));
      float phase = 10.0f * unit(rng);
      const float slope = -0.3f - 0.2f * unit(rng);
      for (int x = 0; x < w; ++x) {
        const int c = chance(rng);
        phase += slope + 0.05f * (unit(rng) - 0.5f) + (c == 0 ? 4.0f * (unit(rng) - 0.5f) : 0.0f);  // a step
        u[r][std::size_t(x)] = phase + 0.3f * float(r);
        float amplitude = 60.0f + 5.0f * unit(rng);
        if (c == 1) amplitude *= 0.3f;  // an amplitude jump
        float mean = 100.0f + 4.0f * unit(rng);
        if (c == 2) mean *= 2.0f;  // a brightness jump
        b[r][std::size_t(x)] = amplitude;
        texture[r][std::size_t(x)] = uint8_t(std::min(255.0f, mean + amplitude));
        state[r][std::size_t(x)] = chance(rng) < 4 ? pixel_state::kDark : kU;
      }
    }
  }
  StepRow row(bool above, bool below, bool two_below) const {
    StepRow s;
    s.width = width;
    s.u = u[1].data();
    s.b = b[1].data();
    s.texture = texture[1].data();
    s.state = state[1].data();
    if (below) {
      s.u_below = u[2].data();
      s.b_below = b[2].data();
      s.texture_below = texture[2].data();
      s.state_below = state[2].data();
    }
    if (above) {
      s.u_above = u[0].data();
      s.state_above = state[0].data();
    }
    if (below && two_below) {
      s.u_two_below = u[3].data();
      s.state_two_below = state[3].data();
    }
    return s;
  }
};

TEST(StepKernels, TheDefinitionFlagsStepsAndJumpsButNotASmoothSlope) {
  // A smooth slope, fully unwrapped: nothing.
  const int w = 40;
  std::vector<float> u(w), b(w, 60.0f);
  std::vector<uint8_t> texture(w, 160), state(w, kU), suspect(w, 9);
  for (int x = 0; x < w; ++x) u[std::size_t(x)] = -0.4f * float(x) + 0.01f * float(x * x % 7);
  StepRow row;
  row.width = w;
  row.u = u.data();
  row.b = b.data();
  row.texture = texture.data();
  row.state = state.data();
  EXPECT_EQ(detail::findStepsReference(row, 0, w, suspect.data()), 0);
  // A depth step between 10 and 11, an amplitude jump at 20/21, a brightness jump at 30/31.
  for (int x = 11; x < w; ++x) u[std::size_t(x)] += 2.0f;
  b[21] = 20.0f;
  texture[31] = 250;
  // The steps beside a depth step look unlike it too; nothing further away is flagged.
  EXPECT_GE(detail::findStepsReference(row, 0, w, suspect.data()), 5);
  for (int x = 0; x < w; ++x) {
    const bool near_feature = (x >= 9 && x <= 11) || (x >= 19 && x <= 22) || (x >= 29 && x <= 32);
    if (!near_feature) {
      EXPECT_EQ(suspect[std::size_t(x)], 0) << x;
    }
  }
  EXPECT_EQ(suspect[10], 1);
  EXPECT_EQ(suspect[20], 1);  // 20 -> 21
  EXPECT_EQ(suspect[21], 1);  // 21 -> 22: back up
  EXPECT_EQ(suspect[30], 1);
  EXPECT_EQ(suspect[31], 1);
  // A pixel that is not unwrapped breaks the pair: no step across it.
  state[10] = pixel_state::kDark;
  detail::findStepsReference(row, 0, w, suspect.data());
  EXPECT_EQ(suspect[10], 0);
  EXPECT_EQ(suspect[9], 0);
}

TEST(StepKernels, SimdRowsFlagTheSameStepsOnEveryTarget) {
  std::mt19937 rng(41);
  uint64_t flagged_x = 0, flagged_y = 0;
  for (int w : {1, 2, 5, 9, 13, 18, 31, 64, 203, 1283}) {
    for (int trial = 0; trial < 6; ++trial) {
      const Rows rows(w, rng);
      const bool above = trial % 2 == 0, below = trial % 3 != 2, two_below = trial % 4 != 3;
      const StepRow row = rows.row(above, below, two_below);
      std::vector<uint8_t> reference(std::size_t(w), 0x55);
      const int found_r = detail::findStepsReference(row, 0, w, reference.data());
      for (uint8_t s : reference) {
        flagged_x += (s & 1) != 0;
        flagged_y += (s & 2) != 0;
      }
      for (const std::string& target : availableSimdTargets()) {
        SCOPED_TRACE(::testing::Message() << target << " width " << w << " trial " << trial);
        ASSERT_TRUE(selectSimdTarget(target).isOk());
        std::vector<uint8_t> simd(std::size_t(w), 0x55);  // every entry must be written
        EXPECT_EQ(detail::findSteps(row, simd.data()), found_r);
        for (int x = 0; x < w; ++x) ASSERT_EQ(simd[std::size_t(x)], reference[std::size_t(x)]) << x;
      }
    }
  }
  ASSERT_TRUE(selectSimdTarget("auto").isOk());
  EXPECT_GT(flagged_x, 200u) << "the comparison must exercise the flags";
  EXPECT_GT(flagged_y, 200u);
}

}  // namespace
}  // namespace fringe
