// Every compiled SIMD target of the wrapped-phase kernel against the double-precision
// reference, on random and edge-case inputs, 8- and 16-bit.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "fringe/decode/simd.h"
#include "fringe/decode/types.h"
#include "fringe/decode/wrapped_phase.h"
#include "test_support.h"

namespace fringe::decode {
namespace {

template <typename T>
struct Planes {
  std::array<Image<T>, 3> frames;
  Planes(int w, int h) {
    for (auto& f : frames) f.reset(w, h);
  }
  FrameTriplet<T> triplet() const { return {frames[0].cview(), frames[1].cview(), frames[2].cview()}; }
};

struct Outputs {
  Image<float> phase, modulation;
  Image<uint8_t> texture, state;
  Outputs(int w, int h) : phase(w, h), modulation(w, h), texture(w, h), state(w, h) {}
  WrapOutputs views() { return {phase.view(), modulation.view(), texture.view(), state.view()}; }
};

double angleDifference(float a, float b) {
  double d = std::fabs(double(a) - double(b));
  return std::min(d, 2.0 * std::numbers::pi - d);
}

template <typename T>
void expectMatchesReference(const Planes<T>& planes, const WrapParams& params, const char* what) {
  const int w = planes.frames[0].width(), h = planes.frames[0].height();
  Outputs ref(w, h);
  const WrapStats ref_stats = wrapPhaseReference(planes.triplet(), params, ref.views());
  for (const std::string& target : availableSimdTargets()) {
    SCOPED_TRACE(std::string(what) + " on " + target);
    ASSERT_TRUE(selectSimdTarget(target).isOk());
    ASSERT_EQ(activeSimdTarget(), target);
    Outputs simd(w, h);
    const WrapStats stats = wrapPhase(planes.triplet(), params, simd.views());
    double worst_phase = 0.0, worst_modulation = 0.0;
    int texture_off = 0, state_off = 0;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        // Phase is undefined where the fringe amplitude is zero; both must still be finite.
        ASSERT_TRUE(std::isfinite(simd.phase.at(x, y)));
        if (ref.modulation.at(x, y) > 1e-3f) {
          worst_phase = std::max(worst_phase, angleDifference(simd.phase.at(x, y), ref.phase.at(x, y)));
        }
        worst_modulation = std::max(worst_modulation, double(std::fabs(simd.modulation.at(x, y) - ref.modulation.at(x, y))));
        texture_off = std::max(texture_off, std::abs(int(simd.texture.at(x, y)) - int(ref.texture.at(x, y))));
        state_off += simd.state.at(x, y) != ref.state.at(x, y);
      }
    }
    EXPECT_LE(worst_phase, 1e-4) << "phase error in radians";
    EXPECT_LE(worst_modulation, 1e-3 * 255.0);
    EXPECT_LE(texture_off, 1);
    // A modulation exactly at the threshold may round either way; anything else must agree.
    EXPECT_LE(state_off, 2);
    EXPECT_EQ(stats.saturated, ref_stats.saturated);
    EXPECT_NEAR(stats.max_modulation, ref_stats.max_modulation, 1e-2);
  }
  ASSERT_TRUE(selectSimdTarget("auto").isOk());
}

TEST(WrappedPhase, SeveralTargetsAreCompiledAndSelectable) {
  const auto targets = availableSimdTargets();
  ASSERT_FALSE(targets.empty());
#if defined(__x86_64__)
  // SSE4 is the least an x86-64 build dispatches to, besides the scalar fallback.
  EXPECT_NE(std::find(targets.begin(), targets.end(), "sse4"), targets.end());
#endif
  EXPECT_FALSE(selectSimdTarget("no-such-isa").isOk());
  EXPECT_TRUE(selectSimdTarget("auto").isOk());
  EXPECT_EQ(activeSimdTarget(), targets.front());
}

TEST(WrappedPhase, RandomEightBitFramesMatchTheReferenceOnEveryTarget) {
  // Odd width exercises the scalar tail of each row.
  Planes<uint8_t> planes(257, 61);
  std::mt19937 rng(42);
  std::uniform_int_distribution<int> sample(0, 255);
  for (auto& f : planes.frames)
    for (std::size_t i = 0; i < f.pixelCount(); ++i) f.data()[i] = uint8_t(sample(rng));
  expectMatchesReference(planes, WrapParams{}, "random 8-bit");
}

TEST(WrappedPhase, EdgeCasesMatchTheReference) {
  // Zeros, full saturation, equal intensities, and one-step differences, in every combination
  // of a small set of levels.
  const std::vector<int> levels = {0, 1, 2, 127, 128, 254, 255};
  const int n = int(levels.size());
  Planes<uint8_t> planes(n * n * n, 3);
  for (int y = 0; y < 3; ++y) {
    for (int i = 0; i < n * n * n; ++i) {
      planes.frames[0].at(i, y) = uint8_t(levels[std::size_t(i % n)]);
      planes.frames[1].at(i, y) = uint8_t(levels[std::size_t((i / n) % n)]);
      planes.frames[2].at(i, y) = uint8_t(levels[std::size_t(i / (n * n))]);
    }
  }
  WrapParams params;
  params.noise_threshold = 0.5f;
  expectMatchesReference(planes, params, "edge levels");
}

TEST(WrappedPhase, SixteenBitFramesMatchTheReference) {
  Planes<uint16_t> planes(133, 40);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> sample(0, 65535);
  for (auto& f : planes.frames)
    for (std::size_t i = 0; i < f.pixelCount(); ++i) f.data()[i] = uint16_t(sample(rng));
  WrapParams params;
  params.saturation_level = 65535.0f;
  params.to_8bit = 255.0f / 65535.0f;
  expectMatchesReference(planes, params, "random 16-bit");
}

TEST(WrappedPhase, RecoversTheProjectedPhaseAndMasks) {
  // One row of a clean fringe of known phase, then a saturated pixel and a dark pixel.
  const int w = 64;
  Planes<uint8_t> planes(w, 1);
  for (int x = 0; x < w - 2; ++x) {
    const double phase = 2.0 * std::numbers::pi * x / 16.0;
    for (int k = 0; k < 3; ++k) {
      planes.frames[std::size_t(k)].at(x, 0) =
          uint8_t(std::lround(120.0 + 100.0 * std::cos(phase + (k - 1) * 2.0 * std::numbers::pi / 3.0)));
    }
  }
  for (int k = 0; k < 3; ++k) {
    planes.frames[std::size_t(k)].at(w - 2, 0) = uint8_t(k == 1 ? 255 : 200);
    planes.frames[std::size_t(k)].at(w - 1, 0) = uint8_t(30 + k);
  }
  Outputs out(w, 1);
  wrapPhase(planes.triplet(), WrapParams{}, out.views());
  for (int x = 0; x < w - 2; ++x) {
    const float expected = test::wrapPhase(float(2.0 * std::numbers::pi * x / 16.0));
    EXPECT_LT(angleDifference(out.phase.at(x, 0), expected), 0.02) << x;
    EXPECT_NEAR(out.modulation.at(x, 0), 100.0f, 1.0f);
    EXPECT_EQ(out.state.at(x, 0), 0);
  }
  EXPECT_EQ(out.state.at(w - 2, 0), pixel_state::kSaturated);
  EXPECT_EQ(out.state.at(w - 1, 0), pixel_state::kDark);
}

}  // namespace
}  // namespace fringe::decode
