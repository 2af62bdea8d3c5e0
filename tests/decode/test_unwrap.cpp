// Spatial unwrapping on synthesised wrapped phase with known truth: both modes exact on clean
// surfaces, every region unwrapped, small regions dropped, and quality guidance making fewer
// errors than the scan-line fill on noisy data. The SIMD ranking pass against its reference.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <random>

#include "fringe/decode/quality.h"
#include "fringe/decode/simd.h"
#include "fringe/decode/types.h"
#include "fringe/decode/unwrap.h"
#include "test_support.h"

namespace fringe::decode {
namespace {

constexpr double kPi = std::numbers::pi;

struct Case {
  int width, height;
  Image<float> truth, wrapped, modulation, unwrapped;
  Image<uint8_t> labels, state;
  Case(int w, int h)
      : width(w), height(h), truth(w, h), wrapped(w, h), modulation(w, h), unwrapped(w, h),
        labels(w, h), state(w, h) {}
};

// truth(x, y) gives the phase or NaN (no surface); noise(x, y) the phase noise sigma there.
std::unique_ptr<Case> makeCase(int w, int h, const std::function<double(int, int)>& truth,
                               const std::function<double(int, int)>& noise = nullptr,
                               uint32_t seed = 3) {
  auto c = std::make_unique<Case>(w, h);
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double t = truth(x, y);
      const double sigma = noise ? noise(x, y) : 0.0;
      c->truth.at(x, y) = float(t);
      c->labels.at(x, y) = std::isnan(t) ? 0 : 1;
      c->state.at(x, y) = std::isnan(t) ? pixel_state::kDark : 0;
      // Phase noise sigma corresponds to a fringe amplitude of about 0.82 / sigma grey levels.
      c->modulation.at(x, y) = float(sigma > 0.0 ? std::min(100.0, 0.82 / sigma) : 100.0);
      const double noisy = std::isnan(t) ? 0.0 : t + sigma * gauss(rng);
      c->wrapped.at(x, y) = test::wrapPhase(float(noisy));
    }
  }
  return c;
}

struct Outcome {
  test::PhaseComparison comparison;
  UnwrapStats stats;
};

Outcome unwrap(Case& c, UnwrapMode mode, int min_region = 64, ImageView<const uint8_t> labels = {}) {
  Image<uint8_t> state(c.width, c.height);
  std::copy(c.state.data(), c.state.data() + c.state.pixelCount(), state.data());
  UnwrapOptions options;
  options.mode = mode;
  options.min_region_pixels = min_region;
  int best = -1;
  if (mode == UnwrapMode::kQuality) best = rankPixelQuality(c.wrapped.cview(), c.modulation.cview(), state.view());
  c.unwrapped.fill(std::nanf(""));
  PhaseUnwrapper unwrapper;
  Outcome o;
  unwrapper.unwrap(c.wrapped.cview(), c.modulation.cview(), state.view(), best, options,
                   c.unwrapped.view(), &o.stats);
  for (std::size_t i = 0; i < state.pixelCount(); ++i) {
    if (state.data()[i] != pixel_state::kUnwrapped) c.unwrapped.data()[i] = std::nanf("");
  }
  o.comparison = test::comparePhase(c.unwrapped.cview(), c.truth.cview(),
                                    labels.empty() ? c.labels.cview() : labels);
  return o;
}

double tiltedPlane(int x, int y) { return 2.0 * kPi * x / 17.0 + 0.05 * y; }

double sphere(int x, int y) {
  const double r2 = ((x - 100.0) * (x - 100.0) + (y - 80.0) * (y - 80.0)) / (70.0 * 70.0);
  return 2.0 * kPi * x / 20.0 + (r2 < 1.0 ? 14.0 * std::sqrt(1.0 - r2) : 0.0);
}

double steps(int x, int y) {
  const double terrace = x < 70 ? 0.0 : (x < 140 ? 2.0 : 4.0);  // steps of 2 rad (< pi)
  return 2.0 * kPi * x / 19.0 + terrace + 0.03 * y;
}

double twoRegions(int x, int y) {
  const double a = (x - 50.0) * (x - 50.0) + (y - 60.0) * (y - 60.0);
  const double b = (x - 150.0) * (x - 150.0) + (y - 60.0) * (y - 60.0);
  if (a < 40.0 * 40.0) return 2.0 * kPi * x / 15.0 + std::sqrt(1600.0 - a) * 0.2;
  if (b < 35.0 * 35.0) return 2.0 * kPi * x / 15.0 - std::sqrt(1225.0 - b) * 0.2 + 5.0;
  return std::nan("");
}

TEST(Unwrap, CleanSurfacesAreExactInBothModes) {
  const std::vector<std::pair<const char*, std::function<double(int, int)>>> surfaces = {
      {"tilted plane", tiltedPlane}, {"sphere", sphere}, {"steps", steps}};
  for (const auto& [name, surface] : surfaces) {
    for (const auto mode : {UnwrapMode::kQuality, UnwrapMode::kFast}) {
      SCOPED_TRACE(std::string(name) + " " + toString(mode));
      auto c = makeCase(210, 160, surface);
      const Outcome o = unwrap(*c, mode);
      EXPECT_EQ(o.comparison.wrong, 0u);
      EXPECT_EQ(o.comparison.missing, 0u);
      EXPECT_LT(o.comparison.rms, 1e-5);
      EXPECT_EQ(o.stats.regions_kept, 1);
    }
  }
}

TEST(Unwrap, EveryDisconnectedRegionIsUnwrappedFromItsOwnSeed) {
  for (const auto mode : {UnwrapMode::kQuality, UnwrapMode::kFast}) {
    SCOPED_TRACE(toString(mode));
    auto c = makeCase(200, 120, twoRegions);
    // Label the two discs separately so each may carry its own offset.
    Image<uint8_t> labels(200, 120);
    for (int y = 0; y < 120; ++y)
      for (int x = 0; x < 200; ++x) labels.at(x, y) = c->labels.at(x, y) ? (x < 100 ? 1 : 2) : 0;
    const Outcome o = unwrap(*c, mode, 64, labels.cview());
    EXPECT_EQ(o.stats.regions_kept, 2);
    EXPECT_EQ(o.comparison.wrong, 0u);
    EXPECT_EQ(o.comparison.missing, 0u);
    for (const RegionInfo& r : o.stats.regions) {
      EXPECT_TRUE(r.kept);
      EXPECT_GT(r.pixels, 3000u);
    }
  }
}

TEST(Unwrap, SmallIslandsAreDroppedAndReported) {
  auto c = makeCase(120, 80, [](int x, int y) {
    if (x >= 100 && x < 103 && y >= 10 && y < 13) return 1.0;  // a 3x3 speck
    return x < 90 ? 2.0 * kPi * x / 15.0 : std::nan("");
  });
  const Outcome o = unwrap(*c, UnwrapMode::kQuality, 64);
  EXPECT_EQ(o.stats.regions_kept, 1);
  ASSERT_EQ(o.stats.regions.size(), 2u);
  EXPECT_EQ(o.stats.removed_pixels, 9u);
  EXPECT_EQ(o.comparison.missing, 9u);  // the speck has truth but no phase, on purpose
}

TEST(Unwrap, SeedsAtTheBestPixelNotTheImageCentre) {
  // The centre is a hole of invalid pixels and the area around it is noisy: a decoder that
  // starts at the centre (the seed's) has nothing good to start from.
  auto c = makeCase(160, 120,
                    [](int x, int y) {
                      const double d = std::hypot(x - 80.0, y - 60.0);
                      return d < 6.0 ? std::nan("") : tiltedPlane(x, y);
                    },
                    [](int x, int y) { return std::hypot(x - 80.0, y - 60.0) < 20.0 ? 0.9 : 0.02; });
  const Outcome o = unwrap(*c, UnwrapMode::kQuality);
  ASSERT_FALSE(o.stats.regions.empty());
  const RegionInfo& first = o.stats.regions.front();
  EXPECT_GT(std::hypot(first.seed_x - 80.0, first.seed_y - 60.0), 20.0);
  // Outside the noisy disc everything is right.
  Image<uint8_t> outside(160, 120);
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 160; ++x) outside.at(x, y) = std::hypot(x - 80.0, y - 60.0) >= 21.0 ? 1 : 0;
  const auto cmp = test::comparePhase(c->unwrapped.cview(), c->truth.cview(), outside.cview());
  EXPECT_EQ(cmp.wrong, 0u);
  EXPECT_EQ(cmp.missing, 0u);
}

TEST(Unwrap, QualityGuidanceMakesFewerErrorsOnNoisyData) {
  // A tilted plane crossed by noisy blobs (phase noise 1.1 rad, low fringe amplitude). The
  // scan-line fill runs straight through them and carries their errors into clean areas; the
  // quality-guided fill goes around and enters the blobs last.
  auto noise = [](int x, int y) {
    const bool blob = std::hypot(x - 70.0, y - 60.0) < 22.0 || std::hypot(x - 150.0, y - 95.0) < 18.0 ||
                      (y > 20 && y < 28 && x > 30 && x < 200);
    return blob ? 1.1 : 0.03;
  };
  uint64_t quality_wrong = 0, fast_wrong = 0, quality_wrong_clean = 0, fast_wrong_clean = 0;
  for (uint32_t seed = 1; seed <= 5; ++seed) {
    auto c = makeCase(220, 150, tiltedPlane, noise, seed);
    const Outcome q = unwrap(*c, UnwrapMode::kQuality);
    quality_wrong += q.comparison.wrong;
    // Errors of the quality-guided result in the clean area (the blobs may be wrong).
    Image<uint8_t> clean(220, 150);
    for (int y = 0; y < 150; ++y)
      for (int x = 0; x < 220; ++x) clean.at(x, y) = noise(x, y) < 0.5 ? 1 : 0;
    quality_wrong_clean += test::comparePhase(c->unwrapped.cview(), c->truth.cview(), clean.cview()).wrong;
    fast_wrong += unwrap(*c, UnwrapMode::kFast).comparison.wrong;
    fast_wrong_clean += test::comparePhase(c->unwrapped.cview(), c->truth.cview(), clean.cview()).wrong;
  }
  RecordProperty("quality_wrong", std::to_string(quality_wrong));
  RecordProperty("fast_wrong", std::to_string(fast_wrong));
  std::printf("noisy plane, 5 seeds: quality-guided %llu wrong pixels (%llu in clean areas), "
              "scan-line %llu (%llu in clean areas)\n", static_cast<unsigned long long>(quality_wrong),
              static_cast<unsigned long long>(quality_wrong_clean),
              static_cast<unsigned long long>(fast_wrong), static_cast<unsigned long long>(fast_wrong_clean));
  // Inside the blobs neither can be right often (1.1 rad of noise); outside them the
  // quality-guided fill must be nearly clean while the scan-line fill carries blob errors out.
  EXPECT_LT(quality_wrong * 2, fast_wrong) << "quality guidance should make far fewer errors";
  EXPECT_LT(quality_wrong_clean * 10, fast_wrong_clean);
}

TEST(Quality, SimdRankingMatchesTheReferenceOnEveryTarget) {
  auto c = makeCase(203, 77, sphere, [](int x, int) { return x < 100 ? 0.05 : 0.6; });
  // Some invalid pixels scattered about, to exercise the neighbour rules.
  for (int i = 0; i < 300; ++i) c->state.data()[(i * 7919) % c->state.pixelCount()] = pixel_state::kDark;
  Image<uint8_t> reference(c->width, c->height);
  std::copy(c->state.data(), c->state.data() + c->state.pixelCount(), reference.data());
  const int reference_best = rankPixelQualityReference(c->wrapped.cview(), c->modulation.cview(), reference.view());
  for (const std::string& target : availableSimdTargets()) {
    SCOPED_TRACE(target);
    ASSERT_TRUE(selectSimdTarget(target).isOk());
    Image<uint8_t> simd(c->width, c->height);
    std::copy(c->state.data(), c->state.data() + c->state.pixelCount(), simd.data());
    const int best = rankPixelQuality(c->wrapped.cview(), c->modulation.cview(), simd.view());
    int worst = 0;
    for (std::size_t i = 0; i < simd.pixelCount(); ++i) {
      ASSERT_EQ(simd.data()[i] > pixel_state::kMaxBadness, reference.data()[i] > pixel_state::kMaxBadness);
      worst = std::max(worst, std::abs(int(simd.data()[i]) - int(reference.data()[i])));
    }
    EXPECT_LE(worst, 1) << "badness steps";
    ASSERT_GE(best, 0);
    EXPECT_LE(std::abs(int(simd.data()[std::size_t(best)]) - int(reference.data()[std::size_t(reference_best)])), 1);
  }
  ASSERT_TRUE(selectSimdTarget("auto").isOk());
}

TEST(Unwrap, SimdRunKernelMatchesTheReferenceOnEveryTarget) {
  // Random walks of phase with steps up to 0.9 pi, wrapped; runs of every length from 1 to 70
  // (across the vector widths and their tails) with the seed at the start, the end and between.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> step(-0.9 * kPi, 0.9 * kPi);
  std::vector<float> wrapped(200);
  double phase = 0.0;
  for (float& w : wrapped) {
    phase += step(rng);
    w = float(std::remainder(phase, 2.0 * kPi));
  }
  wrapped[50] = float(kPi);  // exact +-pi wrapped values
  wrapped[51] = float(-kPi);
  for (const std::string& target : availableSimdTargets()) {
    SCOPED_TRACE(target);
    ASSERT_TRUE(selectSimdTarget(target).isOk());
    for (int begin : {0, 3, 17, 45}) {
      for (int length = 1; length <= 70; ++length) {
        const int end = begin + length - 1;
        for (int seed : {begin, end, begin + length / 2, begin + length / 3}) {
          for (int order : {0, -3, 5}) {
            std::vector<float> expected(wrapped.size(), -99.0f), actual(wrapped.size(), -99.0f);
            unwrapRunReference(wrapped.data(), expected.data(), begin, end, seed, order);
            unwrapRun(wrapped.data(), actual.data(), begin, end, seed, order);
            for (std::size_t i = 0; i < wrapped.size(); ++i) {
              ASSERT_NEAR(actual[i], expected[i], 1e-5f)
                  << "pixel " << i << " run [" << begin << ", " << end << "] seed " << seed;
            }
            // The seed keeps its requested order exactly.
            ASSERT_NEAR(expected[std::size_t(seed)],
                        wrapped[std::size_t(seed)] + 2.0 * kPi * order, 1e-5);
          }
        }
      }
    }
  }
  ASSERT_TRUE(selectSimdTarget("auto").isOk());
}

TEST(Quality, InconsistencyMeasureCountsFringeJumps) {
  Image<float> u(10, 10);
  Image<uint8_t> s(10, 10);
  s.fill(pixel_state::kUnwrapped);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x) u.at(x, y) = float(0.1 * x + (x >= 5 ? 2.0 * kPi : 0.0));
  // 10 rows with one bad horizontal pair each, out of 180 pairs.
  EXPECT_NEAR(unwrapInconsistency(u.cview(), s.cview()), 10.0 / 180.0, 1e-12);
}

}  // namespace
}  // namespace fringe::decode
