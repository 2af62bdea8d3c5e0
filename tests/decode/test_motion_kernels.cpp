// The tracked method's motion-compensation rows (decode/src/motion_kernels.h): the scalar
// definition recovers the newest frame's phase of a moving surface (in place), and every SIMD
// target gives the definition's figures (out of place, every output written).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "fringe/decode/simd.h"
#include "fringe/decode/types.h"
#include "motion_kernels.h"

namespace fringe {
namespace {

using namespace decode;
using detail::MotionRow;
using detail::MotionRowOutputs;

constexpr double kTwoPi = 2.0 * std::numbers::pi;

float wrap(double phase) { return float(std::remainder(phase, kTwoPi)); }

// One row of a surface moving at `rate` rad per frame, the newest frame in `newest_slot`:
// frame k shows A + B cos(phi + delta_k - rate * age_k), phi the phase at the newest instant.
template <typename T>
struct MovingRow {
  static constexpr int kWidth = 203;  // not a multiple of any vector width: the tail runs too
  std::vector<T> frames[3];
  std::vector<T> before;  // the newest slot's pattern one cycle (three frames) earlier
  std::vector<float> phase, phase_before, modulation, modulation_before, truth;
  std::vector<uint8_t> state, state_before;
  std::vector<float> omega, spread;
  MotionRow row;
  MovingRow(double rate, int newest_slot, double amplitude, double offset, std::mt19937& rng) {
    std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi);
    for (auto& f : frames) f.resize(kWidth);
    before.resize(kWidth);
    phase.resize(kWidth);
    phase_before.resize(kWidth);
    modulation.assign(kWidth, float(amplitude * 255.0 / (2.0 * offset)));  // B in 8-bit grey levels
    modulation_before = modulation;
    truth.resize(kWidth);
    state.assign(kWidth, 0);
    state_before.assign(kWidth, 0);
    const double delta[3] = {-kTwoPi / 3, 0.0, kTwoPi / 3};
    for (int x = 0; x < kWidth; ++x) {
      const double phi = angle(rng);
      truth[std::size_t(x)] = wrap(phi);
      for (int k = 0; k < 3; ++k) {
        const int age = (newest_slot - k + 3) % 3;
        frames[k][std::size_t(x)] = T(std::lround(offset + amplitude * std::cos(phi + delta[k] - rate * age)));
      }
      before[std::size_t(x)] = T(std::lround(offset + amplitude * std::cos(phi + delta[newest_slot] - rate * 3)));
      // The uncompensated decode sees the phase displaced by the motion; the window before
      // saw it one frame earlier.
      phase[std::size_t(x)] = wrap(phi - rate);
      phase_before[std::size_t(x)] = wrap(phi - 2.0 * rate);
    }
    omega.assign(std::size_t(kWidth), float(rate));
    spread.assign(std::size_t(kWidth), 0.01f);
    row.width = kWidth;
    row.phase = phase.data();
    row.state = state.data();
    row.phase_before = phase_before.data();
    row.state_before = state_before.data();
    row.modulation = modulation.data();
    row.modulation_before = modulation_before.data();
    row.omega = omega.data();
    row.spread = spread.data();
    for (int k = 0; k < 3; ++k) row.age[k] = (newest_slot - k + 3) % 3;
    row.to_8bit = float(255.0 / (2.0 * offset));  // offset + amplitude stays under 2 offset
  }
};

TEST(MotionKernels, TheDefinitionRecoversTheNewestPhaseOfAMovingSurface) {
  std::mt19937 rng(3);
  for (double rate : {-1.2, -0.4, 0.05, 0.3, 0.9, 1.4}) {
    for (int newest = 0; newest < 3; ++newest) {
      SCOPED_TRACE(::testing::Message() << "rate " << rate << " newest slot " << newest);
      MovingRow<uint16_t> m(rate, newest, 20000.0, 30000.0, rng);
      std::vector<uint8_t> solved(MovingRow<uint16_t>::kWidth, pixel_state::kRemoved);
      std::vector<float> factor(MovingRow<uint16_t>::kWidth);
      const uint64_t rejected = detail::compensateRowReference(
          m.row, m.frames[0].data(), m.frames[1].data(), m.frames[2].data(), m.before.data(),
          MotionRowOutputs{m.phase.data(), m.state.data(), solved.data(), factor.data()});
      EXPECT_EQ(rejected, 0u);
      double worst = 0.0, uncompensated = 0.0;
      for (int x = 0; x < MovingRow<uint16_t>::kWidth; ++x) {
        ASSERT_EQ(solved[std::size_t(x)], 0) << x;
        ASSERT_GT(factor[std::size_t(x)], 0.0f) << x;
        worst = std::max(worst, std::fabs(double(wrap(m.phase[std::size_t(x)] - m.truth[std::size_t(x)]))));
        uncompensated = std::max(uncompensated, std::fabs(std::remainder(rate, kTwoPi)));
      }
      EXPECT_LT(worst, 2e-4) << "rad (16-bit quantisation and the atan2 approximation)";
      EXPECT_GT(uncompensated, 10 * worst);
    }
  }
  // A pixel whose own rate departs from its tile's (an edge sweeping over it) is removed, and
  // so is one whose fringe amplitude changed since the window before (another surface in one
  // of its frames); an amplitude within kAmplitudeChange + kRippleAmplitude |rate| of it (what
  // the motion alone does to an uncompensated amplitude: here 1.65) is kept.
  MovingRow<uint16_t> m(0.5, 2, 20000.0, 30000.0, rng);
  m.phase_before[7] = wrap(m.phase[7] - 1.2);
  m.modulation_before[20] = 0.5f * m.modulation[20];
  m.modulation_before[30] = 0.7f * m.modulation[30];
  // ... and one whose frame a cycle back is another surface's (the window's three frames agree).
  m.before[40] = uint16_t(m.before[40] > 30000 ? m.before[40] - 12000 : m.before[40] + 12000);
  std::vector<uint8_t> solved(MovingRow<uint16_t>::kWidth, pixel_state::kRemoved);
  std::vector<float> factor(MovingRow<uint16_t>::kWidth);
  EXPECT_EQ(detail::compensateRowReference(m.row, m.frames[0].data(), m.frames[1].data(), m.frames[2].data(),
                                           m.before.data(),
                                           MotionRowOutputs{m.phase.data(), m.state.data(), solved.data(),
                                                            factor.data()}),
            3u);
  EXPECT_EQ(m.state[7], pixel_state::kRemoved);
  EXPECT_EQ(factor[7], 0.0f);
  EXPECT_EQ(m.state[20], pixel_state::kRemoved);
  EXPECT_EQ(m.state[30], 0);
  EXPECT_EQ(m.state[40], pixel_state::kRemoved);
}

// Random rows: rates, spreads, holes, missing rates and states of every kind, so that each
// branch (no fringes, no rate, rejected, kept static, re-solved) occurs.
template <typename T>
void compareOnEveryTarget(double amplitude_max, double offset) {
  std::mt19937 rng(29);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f), angle(-3.14159f, 3.14159f);
  std::uniform_int_distribution<int> chance(0, 19);
  constexpr int w = MovingRow<T>::kWidth;
  uint64_t solved_pixels = 0, rejected_pixels = 0, compared = 0;
  for (int trial = 0; trial < 60; ++trial) {
    MovingRow<T> m((unit(rng) - 0.5f) * 3.2f, trial % 3, amplitude_max * (0.2 + 0.8 * unit(rng)), offset, rng);
    for (int x = 0; x < w; ++x) {
      const int c = chance(rng);
      if (c == 0) m.state[std::size_t(x)] = pixel_state::kDark;
      if (c == 1) m.state_before[std::size_t(x)] = pixel_state::kSaturated;
      if (c == 2) m.phase_before[std::size_t(x)] = angle(rng);  // an edge: its own rate
      if (c == 4) m.before[std::size_t(x)] = T(float(offset) * 2.0f * unit(rng));  // another surface
      m.modulation[std::size_t(x)] = float(amplitude_max) * m.row.to_8bit * unit(rng);  // 8-bit grey levels
      // The window before's amplitude: mostly the same, sometimes another surface's.
      m.modulation_before[std::size_t(x)] =
          m.modulation[std::size_t(x)] * (c == 3 ? 0.5f + unit(rng) : 1.0f + 0.05f * (unit(rng) - 0.5f));
    }
    for (int x = 0; x < w; ++x) {  // smooth rates with holes (no rate) and spreads up to the limit
      const std::size_t i = std::size_t(x);
      m.omega[i] = chance(rng) == 0 ? std::nanf("") : m.omega[i] + 0.1f * (unit(rng) - 0.5f);
      m.spread[i] = 0.3f * unit(rng);
    }
    auto run = [&](bool simd, std::vector<float>& phase, std::vector<uint8_t>& state,
                   std::vector<uint8_t>& solved, std::vector<float>& factor) {
      // Out of place, every output pixel filled with garbage first: all must be written.
      phase.assign(std::size_t(w), std::nanf(""));
      state.assign(std::size_t(w), 0x77);
      solved.assign(std::size_t(w), pixel_state::kRemoved);
      factor.assign(std::size_t(w), -1.0f);
      const MotionRowOutputs out{phase.data(), state.data(), solved.data(), factor.data()};
      return simd ? detail::compensateRow(m.row, m.frames[0].data(), m.frames[1].data(), m.frames[2].data(),
                                          m.before.data(), out)
                  : detail::compensateRowReference(m.row, m.frames[0].data(), m.frames[1].data(),
                                                   m.frames[2].data(), m.before.data(), out);
    };
    std::vector<float> phase_r, factor_r;
    std::vector<uint8_t> state_r, solved_r;
    const uint64_t rejected_r = run(false, phase_r, state_r, solved_r, factor_r);
    rejected_pixels += rejected_r;
    for (uint8_t s : solved_r) solved_pixels += s == 0;
    for (const std::string& target : availableSimdTargets()) {
      SCOPED_TRACE(target);
      ASSERT_TRUE(selectSimdTarget(target).isOk());
      std::vector<float> phase_s, factor_s;
      std::vector<uint8_t> state_s, solved_s;
      const uint64_t rejected_s = run(true, phase_s, state_s, solved_s, factor_s);
      // Fused multiply-add may move a pixel lying within rounding of a limit across it.
      uint64_t differences = 0;
      for (int x = 0; x < w; ++x) {
        const std::size_t i = std::size_t(x);
        if (state_s[i] != state_r[i] || solved_s[i] != solved_r[i]) {
          ++differences;
          continue;
        }
        ASSERT_NEAR(factor_s[i], factor_r[i], 1e-4f) << x;
        ASSERT_LT(std::fabs(wrap(phase_s[i] - phase_r[i])), 5e-5f) << x;
        ++compared;
      }
      EXPECT_LE(differences, 1u) << "trial " << trial;
      EXPECT_LE(rejected_s > rejected_r ? rejected_s - rejected_r : rejected_r - rejected_s, 1u);
    }
    ASSERT_TRUE(selectSimdTarget("auto").isOk());
  }
  EXPECT_GT(solved_pixels, 800u) << "the comparison must exercise the re-solve";
  EXPECT_GT(rejected_pixels, 500u) << "and the rejection";
  EXPECT_GT(compared, 10000u);
}

TEST(MotionKernels, SimdRowsMatchTheDefinitionOnEveryTarget8Bit) { compareOnEveryTarget<uint8_t>(120.0, 128.0); }
TEST(MotionKernels, SimdRowsMatchTheDefinitionOnEveryTarget16Bit) { compareOnEveryTarget<uint16_t>(20000.0, 32000.0); }

TEST(MotionKernels, SimdRateSumsMatchTheDefinitionOnEveryTarget) {
  std::mt19937 rng(31);
  std::uniform_real_distribution<float> angle(-3.14159f, 3.14159f), small(-1.7f, 1.7f);
  std::uniform_int_distribution<int> chance(0, 9);
  constexpr int w = 1283;
  std::vector<float> phase(w), before(w);
  std::vector<uint8_t> state(w), state_before(w);
  for (int x = 0; x < w; ++x) {
    phase[std::size_t(x)] = angle(rng);
    before[std::size_t(x)] = wrap(phase[std::size_t(x)] - small(rng));  // some beyond the rate limit
    state[std::size_t(x)] = chance(rng) == 0 ? pixel_state::kDark : 0;
    state_before[std::size_t(x)] = chance(rng) == 0 ? pixel_state::kSaturated : 0;
  }
  std::vector<float> sum_r(w, 0.5f), square_r(w, 0.25f), count_r(w, 1.0f);  // adds to what is there
  for (int y = 0; y < 3; ++y) {
    detail::accumulateRatesReference(phase.data(), before.data(), state.data(), state_before.data(), w,
                                     sum_r.data(), square_r.data(), count_r.data());
  }
  uint64_t counted = 0;
  for (float c : count_r) counted += c > 1.5f;
  ASSERT_GT(counted, 500u);
  ASSERT_LT(counted, uint64_t(w) - 100u) << "the limits must exclude some";
  for (const std::string& target : availableSimdTargets()) {
    SCOPED_TRACE(target);
    ASSERT_TRUE(selectSimdTarget(target).isOk());
    std::vector<float> sum(w, 0.5f), square(w, 0.25f), count(w, 1.0f);
    for (int y = 0; y < 3; ++y) {
      detail::accumulateRates(phase.data(), before.data(), state.data(), state_before.data(), w, sum.data(),
                              square.data(), count.data());
    }
    uint64_t differences = 0;  // a difference within rounding of the rate limit
    for (int x = 0; x < w; ++x) {
      const std::size_t i = std::size_t(x);
      if (count[i] != count_r[i]) {
        ++differences;
        continue;
      }
      ASSERT_NEAR(sum[i], sum_r[i], 1e-5f) << x;
      ASSERT_NEAR(square[i], square_r[i], 1e-5f) << x;
    }
    EXPECT_LE(differences, 1u);
  }
  ASSERT_TRUE(selectSimdTarget("auto").isOk());
}

}  // namespace
}  // namespace fringe
