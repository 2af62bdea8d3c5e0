// The geometric method's one-pass depth: its per-pixel cubic against the exact ray-surface
// triangulation, and the SIMD pass against the scalar definition on every compiled target.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "fringe/decode/geometric_depth.h"
#include "fringe/decode/metric_decoder.h"
#include "fringe/decode/simd.h"

namespace fringe {
namespace {

using namespace decode;

// The decoded (wrapped) phase of projector coordinate u at period P: -2 pi u / P.
float phaseOf(double u, double period) {
  return float(std::remainder(-2.0 * std::numbers::pi * u / period, 2.0 * std::numbers::pi));
}

struct Fixture {
  RigCalibration rig = defaultVirtualRig();
  Triangulator triangulator;
  GeometricDepthTable table;
  double period = 0;
  Fixture(double z_min, double z_max) {
    EXPECT_TRUE(triangulator.prepare(rig, FringeOrientation::kVertical).isOk());
    period = std::ceil(1.05 * geometricPeriodFor(rig, FringeOrientation::kVertical, z_min, z_max));
    auto built = buildGeometricDepthTable(triangulator, period, rig.projector.width, z_min, z_max);
    EXPECT_TRUE(built.isOk()) << built.status().message();
    table = std::move(built.value());
  }
};

// A pass's outputs, the state given as input (copied), and how a SIMD pass's outputs must
// match the scalar definition's.
struct PassOut {
  Image<float> coordinate, depth, x, y, confidence;
  Image<uint8_t> state;
  std::vector<CloudPoint> cloud;
  GeometricDepthStats stats;
  PassOut(const Image<uint8_t>& state_in, const Image<float>* coordinate_in = nullptr) {
    const int w = state_in.width(), h = state_in.height();
    for (Image<float>* i : {&coordinate, &depth, &x, &y, &confidence}) i->reset(w, h);
    if (coordinate_in != nullptr)  // in place, as the decoder calls depthFromCoordinates
      std::copy(coordinate_in->data(), coordinate_in->data() + coordinate_in->pixelCount(), coordinate.data());
    state.reset(w, h);
    std::copy(state_in.data(), state_in.data() + state_in.pixelCount(), state.data());
    cloud.resize(state_in.pixelCount());
  }
  GeometricDepthOutputs outputs() {
    return {coordinate.view(), depth.view(), x.view(), y.view(), confidence.view(), state.view(), cloud.data()};
  }
};

void expectSimdMatches(const PassOut& simd, const PassOut& reference, float coordinate_tolerance) {
  // Fused multiply-add may move a pixel lying within rounding of a range limit across it.
  uint64_t state_differences = 0;
  for (std::size_t i = 0; i < reference.state.pixelCount(); ++i) {
    if (simd.state.data()[i] != reference.state.data()[i]) {
      ++state_differences;
      continue;
    }
    const float zr = reference.depth.data()[i], zs = simd.depth.data()[i];
    if (std::isnan(zr)) {
      ASSERT_TRUE(std::isnan(zs)) << i;
      ASSERT_TRUE(std::isnan(simd.coordinate.data()[i])) << i;
      ASSERT_EQ(simd.confidence.data()[i], 0.0f) << i;
      continue;
    }
    ASSERT_NEAR(zs, zr, 1e-5f * zr) << i;
    ASSERT_NEAR(simd.coordinate.data()[i], reference.coordinate.data()[i], coordinate_tolerance) << i;
    ASSERT_NEAR(simd.x.data()[i], reference.x.data()[i], 1e-3f) << i;
    ASSERT_NEAR(simd.y.data()[i], reference.y.data()[i], 1e-3f) << i;
    ASSERT_EQ(simd.confidence.data()[i], reference.confidence.data()[i]) << i;
  }
  EXPECT_LE(state_differences, 4u);
  EXPECT_EQ(simd.stats.points + simd.stats.rejected, reference.stats.points + reference.stats.rejected);
  if (state_differences == 0) {
    ASSERT_EQ(simd.stats.points, reference.stats.points);
    for (std::size_t k = 0; k < simd.stats.points; ++k) {
      const CloudPoint &a = simd.cloud[k], &b = reference.cloud[k];
      ASSERT_NEAR(a.z, b.z, 1e-5f * b.z) << k;
      ASSERT_NEAR(a.x, b.x, 1e-3f) << k;
      ASSERT_NEAR(a.y, b.y, 1e-3f) << k;
      ASSERT_TRUE(a.r == b.r && a.g == b.g && a.b == b.b && a.pad == 0) << k;
    }
  }
}

TEST(GeometricDepth, CubicFollowsTheExactTriangulation) {
  for (auto [z_min, z_max] :
       {std::pair{900.0, 1100.0}, std::pair{450.0, 650.0}, std::pair{600.0, 1600.0}}) {
    SCOPED_TRACE(z_min);
    Fixture f(z_min, z_max);
    std::printf(
        "window %.0f-%.0f mm, period %.0f px: max fit error %.2e mm, window ends at %.0f mm\n",
        z_min, z_max, f.period, f.table.max_fit_error_mm, f.table.max_depth);
    // Far below the depth noise of any real capture (0.1 mm and up); it grows with the window
    // (5e-3 mm for 600-1600 mm).
    EXPECT_LT(f.table.max_fit_error_mm, 1e-2);
    EXPECT_GE(f.table.max_depth, z_max);
    // Independent spot checks through the whole pass: a pixel lit at depth z decodes to z.
    const int w = f.rig.camera.width, h = f.rig.camera.height;
    Image<float> phase(w, h), modulation(w, h), coordinate(w, h), depth(w, h), x_mm(w, h),
        y_mm(w, h), confidence(w, h);
    Image<uint8_t> texture(w, h), state(w, h);
    modulation.fill(60.0f);
    texture.fill(100);
    state.fill(0);
    std::vector<CloudPoint> cloud(phase.pixelCount());
    std::vector<double> truth(phase.pixelCount());
    std::vector<bool> on_pattern(phase.pixelCount());
    std::mt19937 rng(5);
    // Off the range limits by more than the fit and rounding error, which could cross them.
    std::uniform_real_distribution<double> depth_in(z_min + 0.02, z_max - 0.02);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const double z = depth_in(rng);
        const double u = f.triangulator.coordinateAtDepth(x, y, z);
        truth[std::size_t(y) * std::size_t(w) + std::size_t(x)] = z;
        on_pattern[std::size_t(y) * std::size_t(w) + std::size_t(x)] =
            u >= -0.45 && u <= f.rig.projector.width - 0.55;
        phase.at(x, y) = phaseOf(u, f.period);
      }
    }
    const auto stats =
        geometricDepthReference(f.table, phase.cview(), modulation.cview(), texture.cview(),
                                {coordinate.view(), depth.view(), x_mm.view(), y_mm.view(),
                                 confidence.view(), state.view(), cloud.data()});
    double worst = 0;
    uint64_t missing = 0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
      if (!std::isfinite(depth.data()[i])) {
        missing += on_pattern[i];
        continue;
      }
      worst = std::max(worst, std::fabs(depth.data()[i] - truth[i]));
    }
    // float phase (about 1e-7 of a turn) times the depth per turn sets the floor here.
    EXPECT_LT(worst, 0.01) << "mm";
    EXPECT_EQ(missing, 0u) << "every pixel the pattern lights inside the window gets a depth";
    EXPECT_EQ(stats.points + stats.rejected, truth.size());
  }
}

TEST(GeometricDepth, SimdMatchesTheReferenceOnEveryTarget) {
  Fixture f(850.0, 1150.0);
  const int w = f.rig.camera.width, h = f.rig.camera.height;
  Image<float> phase(w, h), modulation(w, h);
  Image<uint8_t> texture(w, h), state_in(w, h);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> depth_in(700.0, 1300.0);  // some outside the window
  std::uniform_real_distribution<float> amplitude(0.0f, 160.0f);
  std::uniform_int_distribution<int> grey(0, 255), chance(0, 9);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      // Long valid runs (the in-register path) broken by holes and other state codes.
      const bool hole = (x / 37 + y) % 7 == 0 && chance(rng) < 6;
      phase.at(x, y) = phaseOf(f.triangulator.coordinateAtDepth(x, y, depth_in(rng)), f.period);
      modulation.at(x, y) = amplitude(rng);
      texture.at(x, y) = uint8_t(grey(rng));
      state_in.at(x, y) =
          hole ? (chance(rng) < 5 ? pixel_state::kDark : pixel_state::kSaturated) : 0;
    }
  }
  auto run = [&](bool simd) {
    PassOut o(state_in);
    o.stats = simd ? geometricDepth(f.table, phase.cview(), modulation.cview(), texture.cview(), o.outputs())
                   : geometricDepthReference(f.table, phase.cview(), modulation.cview(), texture.cview(),
                                             o.outputs());
    return o;
  };
  const PassOut reference = run(false);
  ASSERT_GT(reference.stats.rejected, 10000u) << "the test must exercise the range rejection";
  for (const std::string& target : availableSimdTargets()) {
    SCOPED_TRACE(target);
    ASSERT_TRUE(selectSimdTarget(target).isOk());
    expectSimdMatches(run(true), reference, 1e-3f);
  }
  ASSERT_TRUE(selectSimdTarget("auto").isOk());
}

TEST(GeometricDepth, CoordinatePassMatchesTheReferenceAndTheTruthOnEveryTarget) {
  // The tracked method's depth from an absolute coordinate: the scalar definition gives the
  // depth the coordinate was made from, and every SIMD target the definition's figures. Inputs
  // mix coordinates inside the window, outside it (either side), NaN, and other state codes.
  Fixture f(700.0, 1030.0);
  const int w = f.rig.camera.width, h = f.rig.camera.height;
  Image<float> coordinate(w, h), modulation(w, h);
  Image<uint8_t> texture(w, h), state_in(w, h);
  std::vector<double> truth(coordinate.pixelCount(), std::nan(""));
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> depth_in(600.0, 1150.0);
  std::uniform_real_distribution<float> amplitude(0.0f, 160.0f);
  std::uniform_int_distribution<int> grey(0, 255), chance(0, 9);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = std::size_t(y) * std::size_t(w) + std::size_t(x);
      const bool hole = (x / 29 + y) % 5 == 0 && chance(rng) < 6;
      const double z = depth_in(rng);
      coordinate.at(x, y) = chance(rng) == 0 ? std::nanf("") : float(f.triangulator.coordinateAtDepth(x, y, z));
      if (z > 700.05 && z < 1029.95 && !hole) truth[i] = z;
      modulation.at(x, y) = amplitude(rng);
      texture.at(x, y) = uint8_t(grey(rng));
      state_in.at(x, y) = hole ? pixel_state::kDark : 0;
    }
  }
  auto run = [&](bool simd) {
    PassOut o(state_in, &coordinate);
    o.stats = simd ? depthFromCoordinates(f.table, o.coordinate.cview(), modulation.cview(), texture.cview(),
                                          o.outputs())
                   : depthFromCoordinatesReference(f.table, o.coordinate.cview(), modulation.cview(),
                                                   texture.cview(), o.outputs());
    return o;
  };
  const PassOut reference = run(false);
  ASSERT_GT(reference.stats.rejected, 10000u) << "the test must exercise the window's limits";
  uint64_t checked = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const float z = reference.depth.data()[i];
    if (std::isnan(truth[i])) continue;
    const bool on_pattern = std::isfinite(coordinate.data()[i]) && coordinate.data()[i] >= -0.5f &&
                            coordinate.data()[i] <= float(f.rig.projector.width) - 0.5f;
    if (!on_pattern) continue;
    ASSERT_TRUE(std::isfinite(z)) << i << " depth " << truth[i];
    ASSERT_NEAR(z, truth[i], 0.01) << i;
    ASSERT_EQ(reference.coordinate.data()[i], coordinate.data()[i]) << i;
    ++checked;
  }
  EXPECT_GT(checked, truth.size() / 3);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (std::isnan(reference.depth.data()[i])) {
      ASSERT_TRUE(std::isnan(reference.coordinate.data()[i])) << i;
    }
  }
  for (const std::string& target : availableSimdTargets()) {
    SCOPED_TRACE(target);
    ASSERT_TRUE(selectSimdTarget(target).isOk());
    expectSimdMatches(run(true), reference, 0.0f);  // the coordinate passes through unchanged
  }
  ASSERT_TRUE(selectSimdTarget("auto").isOk());
}

}  // namespace
}  // namespace fringe
