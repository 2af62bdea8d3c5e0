// Row bands: a decode split across threads (core/row_bands.h) gives the same bits as one
// thread, for the live methods' windows with their motion reference.
#include <gtest/gtest.h>

#include <atomic>
#include <cstring>
#include <memory>
#include <vector>

#include "fringe/capture/virtual_rig.h"
#include "fringe/core/row_bands.h"
#include "fringe/decode/metric_decoder.h"
#include "fringe/decode/pattern_set.h"

namespace fringe {
namespace {

using decode::AbsoluteMethod;

TEST(RowBands, EveryRowOnceInOrderedBandsWhateverTheSplit) {
  for (int threads : {1, 2, 3, 5}) {
    RowBands bands(threads);
    for (int rows : {0, 1, 7, 8, 480, 1081}) {
      for (int align : {1, 8}) {
        std::vector<std::atomic<int>> seen(static_cast<std::size_t>(rows));
        std::vector<int> firsts(std::size_t(threads), -1), lasts(std::size_t(threads), -1);
        bands.run(rows, align, [&](int band, int first, int last) {
          firsts[std::size_t(band)] = first;
          lasts[std::size_t(band)] = last;
          for (int y = first; y < last; ++y) seen[std::size_t(y)].fetch_add(1);
        });
        for (int y = 0; y < rows; ++y) ASSERT_EQ(seen[std::size_t(y)].load(), 1) << threads << " " << rows << " " << y;
        int expected_first = 0;
        for (int b = 0; b < threads; ++b) {
          EXPECT_EQ(firsts[std::size_t(b)], expected_first) << "bands in row order, none skipped";
          if (b + 1 < threads) {
            EXPECT_EQ(firsts[std::size_t(b)] % align, 0);
          }
          expected_first = lasts[std::size_t(b)];
        }
        EXPECT_EQ(expected_first, rows);
      }
    }
  }
}

// A sphere moving 3 mm/frame sideways and 1 mm/frame nearer before a wall, as the live stream
// (frame f shows pattern f mod 3); windows 3.. decoded with their motion reference.
struct Stream {
  decode::RigCalibration rig = decode::defaultVirtualRig();
  decode::MetricDecodeOptions options;
  std::vector<Image<uint8_t>> frames;
};

Stream render(AbsoluteMethod method, double period, int count) {
  Stream s;
  auto scene = capture::parseSceneSpec("plane at=0,0,1000; sphere r=150 at=-40,0,850 vel=3,0,-1");
  EXPECT_TRUE(scene.isOk());
  capture::PhotometricOptions photometric;
  photometric.exposure = 0.6;
  auto rig = capture::VirtualRig::create(s.rig, scene.value(), photometric);
  EXPECT_TRUE(rig.isOk());
  s.options.patterns.method = method;
  s.options.patterns.period = period;
  s.options.z_min = 650.0;
  s.options.z_max = 1030.0;
  auto patterns = decode::generatePatternSet(s.options.patterns);
  EXPECT_TRUE(patterns.isOk());
  for (int f = 0; f < count; ++f) {
    s.frames.emplace_back(s.rig.camera.width, s.rig.camera.height);
    EXPECT_TRUE((*rig)->render(f, (*patterns)[std::size_t(f % 3)].cview(), s.frames.back().view()).isOk());
  }
  return s;
}

template <typename T>
uint64_t differing(const Image<T>& a, const Image<T>& b) {
  uint64_t n = 0;
  for (std::size_t i = 0; i < a.pixelCount(); ++i) n += std::memcmp(a.data() + i, b.data() + i, sizeof(T)) != 0;
  return n;
}

void expectSameDecodes(AbsoluteMethod method, double period) {
  const Stream s = render(method, period, 9);
  decode::MetricDecoder alone, split;
  ASSERT_TRUE(alone.prepare(s.rig, s.options).isOk());
  ASSERT_TRUE(split.prepare(s.rig, s.options).isOk());
  RowBands bands(3);  // 480 rows in bands of 160: the motion tiles (8 rows) split unevenly too
  split.setRowBands(&bands);
  decode::SequentialOrderTrack track_alone, track_split;
  if (method == AbsoluteMethod::kTracked) {
    alone.setOrderTrack(&track_alone);
    split.setOrderTrack(&track_split);
  }
  for (int newest = 3; newest < 9; ++newest) {
    SCOPED_TRACE(newest);
    std::vector<ImageView<const uint8_t>> views(3);
    for (int k = newest - 2; k <= newest; ++k) views[std::size_t(k % 3)] = s.frames[std::size_t(k)].cview();
    // Odd windows without a sequence number: those recompute the motion reference (in bands).
    const uint64_t label = newest % 2 ? decode::MetricDecoder::kNoSequence : uint64_t(newest);
    const Status a = alone.decode(views, s.frames[std::size_t(newest)].cview(),
                                  s.frames[std::size_t(newest - 3)].cview(), label);
    const Status b = split.decode(views, s.frames[std::size_t(newest)].cview(),
                                  s.frames[std::size_t(newest - 3)].cview(), label);
    ASSERT_EQ(a.isOk(), b.isOk()) << a.message() << " / " << b.message();
    if (!a.isOk()) continue;
    const decode::MetricResult& x = alone.result();
    const decode::MetricResult& y = split.result();
    EXPECT_GT(x.cloud_size, 10000u);
    EXPECT_EQ(differing(x.wrapped, y.wrapped), 0u);
    EXPECT_EQ(differing(x.modulation, y.modulation), 0u);
    EXPECT_EQ(differing(x.state, y.state), 0u);
    EXPECT_EQ(differing(x.coordinate, y.coordinate), 0u);
    EXPECT_EQ(differing(x.depth, y.depth), 0u);
    EXPECT_EQ(differing(x.confidence, y.confidence), 0u);
    EXPECT_EQ(x.rejected_motion, y.rejected_motion);
    EXPECT_EQ(x.rejected_range, y.rejected_range);
    // The depth-step cuts and the votes run in bands too: the same cuts, regions and decisions.
    EXPECT_EQ(x.rejected_discontinuity, y.rejected_discontinuity);
    EXPECT_EQ(x.rejected_track, y.rejected_track);
    EXPECT_EQ(x.marker_regions, y.marker_regions);
    EXPECT_EQ(x.marker_regions_resolved, y.marker_regions_resolved);
    EXPECT_EQ(x.tracked_regions, y.tracked_regions);
    EXPECT_EQ(x.tracking_refused, y.tracking_refused);
    if (method == AbsoluteMethod::kTracked) {
      EXPECT_GT(x.rejected_discontinuity, 0u) << "the sphere's outline is cut";
      if (newest > 3) {
        EXPECT_GT(x.tracked_regions, 0) << "the previous window's coordinates voted";
      }
    }
    ASSERT_EQ(x.cloud_size, y.cloud_size);
    EXPECT_EQ(std::memcmp(x.cloud_storage.data(), y.cloud_storage.data(), x.cloud_size * sizeof(decode::CloudPoint)), 0)
        << "the bands' points in row order";
  }
}

TEST(RowBands, TrackedWindowsSplitAcrossThreadsAreBitIdentical) { expectSameDecodes(AbsoluteMethod::kTracked, 20.0); }

TEST(RowBands, GeometricWindowsSplitAcrossThreadsAreBitIdentical) { expectSameDecodes(AbsoluteMethod::kGeometric, 260.0); }

}  // namespace
}  // namespace fringe
