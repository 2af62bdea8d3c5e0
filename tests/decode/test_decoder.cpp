// The whole decoder on synthetic captures with known phase: accuracy, detection of fringe
// orientation and shift direction, invariance to frame order, 16-bit input, masks, the seed
// depth model, and failures for bad frames.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "fringe/capture/synthetic_fringes.h"
#include "fringe/decode/decoder.h"
#include "fringe/decode/simd.h"
#include "test_support.h"

namespace fringe::decode {
namespace {

capture::SyntheticCapture render(capture::SyntheticOptions o) {
  auto c = capture::renderSyntheticFringes(o);
  EXPECT_TRUE(c) << c.status().message();
  return std::move(c.value());
}

FrameTriplet<uint8_t> frames(const capture::SyntheticCapture& c, int a = 0, int b = 1, int d = 2) {
  return {c.frames8[std::size_t(a)].cview(), c.frames8[std::size_t(b)].cview(), c.frames8[std::size_t(d)].cview()};
}

Image<uint8_t> litLabels(const capture::SyntheticCapture& c) {
  Image<uint8_t> labels(c.region.width(), c.region.height());
  std::copy(c.region.data(), c.region.data() + c.region.pixelCount(), labels.data());
  return labels;
}

TEST(Decoder, SphereIsDecodedExactlyInBothModes) {
  capture::SyntheticOptions o;
  const auto cap = render(o);
  for (const auto mode : {UnwrapMode::kQuality, UnwrapMode::kFast}) {
    SCOPED_TRACE(toString(mode));
    DecodeOptions options;
    options.unwrap.mode = mode;
    ThreePhaseDecoder decoder(options);
    ASSERT_TRUE(decoder.decode(frames(cap)).isOk());
    const auto& r = decoder.result();
    const auto labels = litLabels(cap);
    const auto cmp = test::comparePhase(r.unwrapped.cview(), cap.true_phase.cview(), labels.cview());
    EXPECT_EQ(cmp.wrong, 0u);
    EXPECT_EQ(cmp.missing, 0u);
    // One grey level of noise on a 90-level fringe: about 0.009 rad of phase noise.
    EXPECT_LT(cmp.rms, 0.02);
    EXPECT_EQ(r.cloud_size, r.wrapped.pixelCount());
    EXPECT_EQ(r.orientation, FringeOrientation::kVertical);
    EXPECT_EQ(r.direction, ShiftDirection::kForward);
  }
}

TEST(Decoder, DetectsHorizontalFringes) {
  capture::SyntheticOptions o;
  o.vertical_fringes = false;
  o.shape = capture::SyntheticShape::kPlane;
  const auto cap = render(o);
  ThreePhaseDecoder decoder{DecodeOptions{}};
  ASSERT_TRUE(decoder.decode(frames(cap)).isOk());
  EXPECT_EQ(decoder.result().orientation, FringeOrientation::kHorizontal);
  EXPECT_TRUE(decoder.result().orientation_detected);
}

// The unwrapped phase of `other` minus that of `base`, which should be one constant.
void expectConstantOffset(const DecodeResult& base, const DecodeResult& other, double tolerance) {
  double sum = 0.0, sq = 0.0;
  uint64_t n = 0;
  for (std::size_t i = 0; i < base.unwrapped.pixelCount(); ++i) {
    const float a = base.unwrapped.data()[i], b = other.unwrapped.data()[i];
    if (std::isnan(a) || std::isnan(b)) continue;
    sum += double(b) - double(a);
    sq += (double(b) - double(a)) * (double(b) - double(a));
    ++n;
  }
  ASSERT_GT(n, base.unwrapped.pixelCount() * 9 / 10);
  const double mean = sum / double(n);
  EXPECT_LT(std::sqrt(std::max(0.0, sq / double(n) - mean * mean)), tolerance);
}

TEST(Decoder, ReversedFramesGiveTheSameSurface) {
  const auto cap = render(capture::SyntheticOptions{});
  ThreePhaseDecoder forward{DecodeOptions{}};
  ThreePhaseDecoder reverse{DecodeOptions{}};
  ASSERT_TRUE(forward.decode(frames(cap)).isOk());
  ASSERT_TRUE(reverse.decode(frames(cap, 2, 1, 0)).isOk());
  EXPECT_EQ(reverse.result().direction, ShiftDirection::kReverse);
  EXPECT_TRUE(reverse.result().direction_detected);
  expectConstantOffset(forward.result(), reverse.result(), 1e-4);
}

TEST(Decoder, AnyRotationOfTheThreeFramesGivesTheSameSurface) {
  const auto cap = render(capture::SyntheticOptions{});
  ThreePhaseDecoder base{DecodeOptions{}};
  ASSERT_TRUE(base.decode(frames(cap)).isOk());
  for (const auto& order : {std::array<int, 3>{1, 2, 0}, std::array<int, 3>{2, 0, 1},
                            std::array<int, 3>{0, 2, 1}, std::array<int, 3>{1, 0, 2}}) {
    SCOPED_TRACE(std::to_string(order[0]) + std::to_string(order[1]) + std::to_string(order[2]));
    ThreePhaseDecoder other{DecodeOptions{}};
    ASSERT_TRUE(other.decode(frames(cap, order[0], order[1], order[2])).isOk());
    expectConstantOffset(base.result(), other.result(), 1e-4);
  }
}

TEST(Decoder, SixteenBitInputKeepsItsPrecision) {
  // Without sensor noise, 8-bit quantisation alone costs about 0.0026 rad of phase at this
  // fringe amplitude; 16-bit input must decode to the same surface with far less error.
  capture::SyntheticOptions o;
  o.noise_sigma = 0.0;
  const auto cap8 = render(o);
  o.bit_depth = 16;
  const auto cap16 = render(o);
  ThreePhaseDecoder d8{DecodeOptions{}}, d16{DecodeOptions{}};
  ASSERT_TRUE(d8.decode(frames(cap8)).isOk());
  ASSERT_TRUE(d16.decode({cap16.frames16[0].cview(), cap16.frames16[1].cview(), cap16.frames16[2].cview()}, 16).isOk());
  const auto labels = litLabels(cap8);
  const auto e8 = test::comparePhase(d8.result().unwrapped.cview(), cap8.true_phase.cview(), labels.cview());
  const auto e16 = test::comparePhase(d16.result().unwrapped.cview(), cap16.true_phase.cview(), labels.cview());
  EXPECT_EQ(e16.wrong, 0u);
  EXPECT_GT(e8.rms, 1e-3);
  EXPECT_LT(e16.rms, e8.rms / 10.0);
  EXPECT_NEAR(d16.result().modulation.at(100, 100), d8.result().modulation.at(100, 100), 0.5);
}

TEST(Decoder, SeparateObjectsAreSeparateRegionsAndTheBackgroundIsMasked) {
  capture::SyntheticOptions o;
  o.shape = capture::SyntheticShape::kTwoObjects;
  const auto cap = render(o);
  ThreePhaseDecoder decoder{DecodeOptions{}};
  ASSERT_TRUE(decoder.decode(frames(cap)).isOk());
  const auto& r = decoder.result();
  EXPECT_EQ(r.unwrap_stats.regions_kept, 2);
  uint64_t lit = 0;
  for (std::size_t i = 0; i < cap.region.pixelCount(); ++i) lit += cap.region.data()[i] != 0;
  EXPECT_NEAR(double(r.cloud_size), double(lit), 0.01 * double(lit));
  const auto labels = litLabels(cap);
  EXPECT_EQ(test::comparePhase(r.unwrapped.cview(), cap.true_phase.cview(), labels.cview()).wrong, 0u);
}

TEST(Decoder, SaturatedPixelsAreMaskedAndErosionTrimsEdges) {
  capture::SyntheticOptions o;
  o.offset = 170.0;  // peaks of 20 + 170 + 90 clip at 255
  const auto cap = render(o);
  ThreePhaseDecoder decoder{DecodeOptions{}};
  ASSERT_TRUE(decoder.decode(frames(cap)).isOk());
  EXPECT_GT(decoder.result().wrap_stats.saturated, cap.region.pixelCount() / 10);
  for (std::size_t i = 0; i < cap.region.pixelCount(); ++i) {
    const uint8_t* p[3] = {cap.frames8[0].data(), cap.frames8[1].data(), cap.frames8[2].data()};
    if (p[0][i] == 255 || p[1][i] == 255 || p[2][i] == 255) {
      ASSERT_TRUE(std::isnan(decoder.result().depth.data()[i]));
    }
  }
  DecodeOptions eroded;
  eroded.erode_pixels = 2;
  ThreePhaseDecoder trimmed(eroded);
  ASSERT_TRUE(trimmed.decode(frames(cap)).isOk());
  EXPECT_LT(trimmed.result().cloud_size, decoder.result().cloud_size);
}

TEST(Decoder, DepthFollowsTheSeedModel) {
  capture::SyntheticOptions o;
  o.shape = capture::SyntheticShape::kPlane;
  const auto cap = render(o);
  DecodeOptions options;
  options.zscale = 50.0;
  options.zskew = 12.0;
  ThreePhaseDecoder decoder(options);
  ASSERT_TRUE(decoder.decode(frames(cap)).isOk());
  const auto& r = decoder.result();
  for (const auto& [x, y] : {std::pair{10, 10}, std::pair{320, 240}, std::pair{600, 400}}) {
    const double cycles = r.unwrapped.at(x, y) / (2.0 * std::numbers::pi);
    const double plane = 0.5 - (x - 320.0) / 12.0;  // vertical fringes: the plane runs along x
    EXPECT_NEAR(r.depth.at(x, y), (cycles - plane) * 50.0, 1e-3);
  }
  // The cloud lists points in raster order, centred, y up.
  const CloudPoint& p = r.cloud_storage[std::size_t(240) * 640 + 320];
  EXPECT_FLOAT_EQ(p.x, 0.0f);
  EXPECT_FLOAT_EQ(p.y, 0.0f);
  EXPECT_FLOAT_EQ(p.z, r.depth.at(320, 240));
}

TEST(Decoder, SimdDepthMatchesTheReference) {
  const auto cap = render(capture::SyntheticOptions{});
  ThreePhaseDecoder decoder{DecodeOptions{}};
  ASSERT_TRUE(decoder.decode(frames(cap)).isOk());
  const auto& r = decoder.result();
  const SeedDepthModel model{130.0, 24.0, FringeOrientation::kVertical};
  for (const std::string& target : availableSimdTargets()) {
    SCOPED_TRACE(target);
    ASSERT_TRUE(selectSimdTarget(target).isOk());
    Image<float> u1(r.width, r.height), u2(r.width, r.height), d1(r.width, r.height), d2(r.width, r.height);
    std::copy(r.unwrapped.data(), r.unwrapped.data() + r.unwrapped.pixelCount(), u1.data());
    std::copy(r.unwrapped.data(), r.unwrapped.data() + r.unwrapped.pixelCount(), u2.data());
    // Holes at scattered pixels so vectors mix packed and skipped points.
    Image<uint8_t> state(r.width, r.height);
    std::copy(r.state.data(), r.state.data() + r.state.pixelCount(), state.data());
    for (std::size_t i = 0; i < state.pixelCount(); i += 997) state.data()[i] = pixel_state::kRemoved;
    std::vector<CloudPoint> c1(u1.pixelCount()), c2(u1.pixelCount());
    const auto n1 = computeSeedDepthReference(u1.view(), state.cview(), r.texture.cview(), nullptr, model, d1.view(), c1.data());
    const auto n2 = computeSeedDepth(u2.view(), state.cview(), r.texture.cview(), nullptr, model, d2.view(), c2.data());
    ASSERT_EQ(n1, n2);
    ASSERT_LT(n1, r.wrapped.pixelCount());
    for (std::size_t i = 0; i < n1; ++i) {
      ASSERT_NEAR(c1[i].z, c2[i].z, 1e-3f);
      ASSERT_EQ(c1[i].x, c2[i].x);
      ASSERT_EQ(c1[i].y, c2[i].y);
      ASSERT_EQ(c1[i].r, c2[i].r);
      ASSERT_EQ(c1[i].g, c2[i].g);
      ASSERT_EQ(c1[i].b, c2[i].b);
      ASSERT_EQ(c1[i].pad, c2[i].pad);
    }
    for (std::size_t i = 0; i < d1.pixelCount(); ++i) {
      ASSERT_EQ(std::isnan(d1.data()[i]), std::isnan(d2.data()[i])) << i;
      ASSERT_EQ(std::isnan(u1.data()[i]), std::isnan(u2.data()[i])) << i;
    }
  }
  ASSERT_TRUE(selectSimdTarget("auto").isOk());
}

TEST(Decoder, FailsClearlyOnDarkOrMismatchedFrames) {
  Image<uint8_t> dark(64, 48);
  dark.fill(3);
  ThreePhaseDecoder decoder{DecodeOptions{}};
  Status s = decoder.decode({dark.cview(), dark.cview(), dark.cview()});
  EXPECT_EQ(s.code(), ErrorCode::kBadInput);
  EXPECT_NE(s.message().find("noise threshold"), std::string::npos) << s.message();

  Image<uint8_t> small(32, 48);
  small.fill(100);
  s = decoder.decode({dark.cview(), small.cview(), dark.cview()});
  EXPECT_EQ(s.code(), ErrorCode::kBadInput);
  EXPECT_NE(s.message().find("frame 2 is 32x48"), std::string::npos) << s.message();
}

TEST(DecodeOptions, CheckListsEveryProblem) {
  DecodeOptions o;
  o.noise_threshold = -1.0f;
  o.erode_pixels = 99;
  o.unwrap.levels = 1;
  o.zscale = 0.0;
  EXPECT_EQ(o.check().size(), 4u);
  EXPECT_TRUE(DecodeOptions{}.check().empty());
}

}  // namespace
}  // namespace fringe::decode
