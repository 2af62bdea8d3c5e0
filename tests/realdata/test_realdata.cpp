// The seed project's real captures (../shared/data/real), decoded in place. No calibration or
// ground truth exists for them, so the checks are what a user would look at: enough of the
// subject decodes, the unwrapped phase is consistent between neighbours, and the seed's own
// settings are accepted. Skipped, with the reason, where ../shared is absent.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "fringe/decode/decoder.h"
#include "fringe/io/image_io.h"
#include "test_support.h"

namespace fringe {
namespace {

struct RealSet {
  const char* name;
  std::array<const char*, 3> files;
  // Bounds, from what the subject occupies in the frames (the rest is dark background) and a
  // margin below the measured figure so noise in the decoder's tuning does not flap the test.
  double min_valid_fraction;
  double max_valid_fraction;
  double max_inconsistency_quality;  // fraction of neighbour pairs more than pi apart
  double max_inconsistency_fast;
};

const RealSet kSets[] = {
    // Measured (quality / fast): instructable 0.678 valid, 3.1e-4 / 3.8e-3 inconsistent;
    // kyle 0.353, 1.4e-5 / 4.7e-6; decode-example 0.724, 3.7e-4 / 4.5e-3.
    {"instructable", {"phase1.jpg", "phase2.jpg", "phase3.jpg"}, 0.55, 0.85, 1e-3, 1e-2},
    {"kyle", {"phase1.png", "phase2.png", "phase3.png"}, 0.28, 0.50, 1e-3, 1e-2},
    {"decode-example", {"0.jpg", "1.jpg", "2.jpg"}, 0.60, 0.90, 1e-3, 1e-2},
};

class RealData : public ::testing::TestWithParam<RealSet> {};

TEST_P(RealData, DecodesWithPlausibleCoverageAndConsistentPhase) {
  const RealSet& set = GetParam();
  const std::string dir = test::realDataDir(set.name);
  if (dir.empty()) GTEST_SKIP() << "../shared/data/real/" << set.name << " is absent beside the checkout";
  std::array<io::LoadedImage, 3> frames;
  for (std::size_t i = 0; i < 3; ++i) {
    auto image = io::loadImage(dir + "/" + set.files[i]);
    ASSERT_TRUE(image) << image.status().message();
    frames[i] = std::move(image.value());
  }
  double inconsistency_of[2] = {0.0, 0.0};
  for (const auto mode : {decode::UnwrapMode::kQuality, decode::UnwrapMode::kFast}) {
    SCOPED_TRACE(decode::toString(mode));
    decode::DecodeOptions options;
    options.unwrap.mode = mode;
    decode::ThreePhaseDecoder decoder(options);
    ASSERT_TRUE(decoder.decode({frames[0].luma8.cview(), frames[1].luma8.cview(), frames[2].luma8.cview()}).isOk());
    const auto& r = decoder.result();
    const double valid = double(r.cloud_size) / double(r.wrapped.pixelCount());
    const double inconsistency = decode::unwrapInconsistency(r.unwrapped.cview(), r.state.cview());
    std::printf("%s %s: valid %.3f, inconsistency %.2e, regions %d, %s fringes, %s shift\n", set.name,
                decode::toString(mode), valid, inconsistency, r.unwrap_stats.regions_kept,
                decode::toString(r.orientation), decode::toString(r.direction));
    EXPECT_GE(valid, set.min_valid_fraction);
    EXPECT_LE(valid, set.max_valid_fraction);
    const bool quality = mode == decode::UnwrapMode::kQuality;
    inconsistency_of[quality ? 0 : 1] = inconsistency;
    EXPECT_LE(inconsistency, quality ? set.max_inconsistency_quality : set.max_inconsistency_fast);
    // The seed's sets were shot in portrait with the projector on its side: horizontal fringes,
    // and frames in the seed's own order.
    EXPECT_EQ(r.orientation, decode::FringeOrientation::kHorizontal);
    EXPECT_EQ(r.direction, decode::ShiftDirection::kForward);
  }
  // On real noise, quality guidance leaves fewer fringe jumps than the scan-line fill (10x
  // fewer on instructable and decode-example); where both are near perfect (kyle: a few pairs
  // in 200k) it may not, but never by a meaningful amount.
  EXPECT_LE(inconsistency_of[0], std::max(inconsistency_of[1], 1e-4));
}

void PrintTo(const RealSet& set, std::ostream* os) { *os << set.name; }

INSTANTIATE_TEST_SUITE_P(SeedCaptures, RealData, ::testing::ValuesIn(kSets),
                         [](const auto& param_info) {
                           std::string n = param_info.param.name;
                           for (char& c : n) if (c == '-') c = '_';
                           return n;
                         });

TEST(RealDataCli, DecodeExampleWithTheSeedAppSettings) {
  // The seed decode app's settings for this set: rangeThreshold 15.6, depthScale 73.3,
  // depthSkew -32.2. Its range threshold is max-min of the three samples, about 1.5-1.7 times
  // the fringe amplitude Fringe thresholds on.
  const std::string dir = test::realDataDir("decode-example");
  if (dir.empty()) GTEST_SKIP() << "../shared/data/real/decode-example is absent beside the checkout";
  test::TempDir out;
  const auto r = test::runFringe({"decode", dir + "/0.jpg", dir + "/1.jpg", dir + "/2.jpg", "-o", out.path(),
                                  "--noise-threshold", "9.5", "--zscale", "73.3", "--zskew", "-32.2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(out.file("report.json"));
  const auto report = nlohmann::json::parse(in);
  EXPECT_GT(report["valid_fraction"].get<double>(), 0.5);
  EXPECT_EQ(report["parameters"]["zscale"].get<double>(), 73.3);
  EXPECT_TRUE(std::filesystem::exists(out.file("mesh.obj")));
}

}  // namespace
}  // namespace fringe
