// The real-time pipeline end to end on the virtual rig: every depth frame against the rig's
// ground truth for its camera frame, frame accounting, restarts on dropped / reordered /
// unknown frames (never a wrong depth frame), fringe orders stable over 100 frames, and drops
// counted when the camera outruns the decoder.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <mutex>

#include "fringe/capture/free_run_rig.h"
#include "fringe/capture/virtual_camera.h"
#include "fringe/capture/truth_comparison.h"
#include "fringe/decode/metric_decoder.h"
#include "fringe/sync/flip_timeline.h"
#include "fringe/sync/frame_matcher.h"
#include "fringe/pipeline/pipeline.h"
#include "fringe/pipeline/timeline_assigner.h"

namespace fringe {
namespace {

constexpr int kWidth = 640, kHeight = 480;
const char* kScene = "head at=0,0,800";
constexpr double kZMin = 680.0, kZMax = 920.0;

struct Rig {
  decode::RigCalibration calibration = decode::defaultVirtualRig(kWidth, kHeight);
  decode::PatternSetSpec spec;
  Rig() {
    spec.method = decode::AbsoluteMethod::kGeometric;
    spec.projector_width = calibration.projector.width;
    spec.projector_height = calibration.projector.height;
    spec.period =
        std::ceil(1.05 * decode::geometricPeriodFor(calibration, spec.orientation, kZMin, kZMax));
  }
  std::unique_ptr<capture::VirtualCamera> camera(const std::string& scene, uint64_t frames,
                                                 bool paced, double fps, int loop = 6) const {
    capture::PhotometricOptions ph;
    ph.exposure = 0.6;
    capture::VirtualCameraOptions o;
    o.fps = fps;
    o.paced = paced;
    o.frame_limit = frames;
    o.loop_frames = loop;
    auto patterns = decode::generatePatternSet(spec);
    auto made = capture::VirtualCamera::create(calibration, capture::parseSceneSpec(scene).value(),
                                               ph, std::move(patterns.value()), o);
    EXPECT_TRUE(made.isOk()) << made.status().message();
    return std::move(made.value());
  }
  pipeline::PipelineOptions options() const {
    pipeline::PipelineOptions o;
    o.decode.patterns = spec;
    o.decode.z_min = kZMin;
    o.decode.z_max = kZMax;
    return o;
  }
};

// A source in front of another that loses, repeats, reorders or mislabels chosen frames, the
// faults a camera and a sync link produce.
class FaultySource : public capture::FrameSource {
 public:
  // kProjectorSlip: from this frame on the projector is one pattern behind the count (it
  // showed a pattern twice): each frame carries the pixels of the one before, its label kept.
  enum class Fault { kNone, kDrop, kSwapWithNext, kUnknownPattern, kWrongPattern, kProjectorSlip };
  FaultySource(std::unique_ptr<capture::FrameSource> inner, std::map<uint64_t, Fault> faults)
      : inner_(std::move(inner)), faults_(std::move(faults)) {}
  capture::SourceFormat format() const override { return inner_->format(); }
  bool live() const override { return inner_->live(); }
  Result<capture::ReadOutcome> read(Frame& frame) override {
    if (held_) {  // the frame swapped behind its successor
      frame.info = held_->info;
      std::copy(held_->pixels8.data(), held_->pixels8.data() + held_->pixels8.pixelCount(),
                frame.pixels8.data());
      held_.reset();
      return capture::ReadOutcome::kFrame;
    }
    for (;;) {
      auto got = inner_->read(frame);
      if (!got || *got != capture::ReadOutcome::kFrame) return got;
      const auto it = faults_.find(frame.info.sequence);
      const Fault fault = it == faults_.end() ? Fault::kNone : it->second;
      if (fault == Fault::kDrop) continue;
      if (fault == Fault::kProjectorSlip) slipping_ = true;
      if (slipping_) {
        if (previous_.empty()) previous_.reset(frame.pixels8.width(), frame.pixels8.height());
        std::swap_ranges(frame.pixels8.data(), frame.pixels8.data() + frame.pixels8.pixelCount(),
                         previous_.data());
      } else {
        if (previous_.empty()) previous_.reset(frame.pixels8.width(), frame.pixels8.height());
        std::copy(frame.pixels8.data(), frame.pixels8.data() + frame.pixels8.pixelCount(),
                  previous_.data());
      }
      if (fault == Fault::kUnknownPattern) frame.info.pattern_index = -1;
      if (fault == Fault::kWrongPattern)
        frame.info.pattern_index = (frame.info.pattern_index + 1) % 3;
      if (fault == Fault::kSwapWithNext) {
        held_ = std::make_unique<Frame>();
        held_->info = frame.info;
        held_->pixels8.reset(frame.pixels8.width(), frame.pixels8.height());
        std::copy(frame.pixels8.data(), frame.pixels8.data() + frame.pixels8.pixelCount(),
                  held_->pixels8.data());
        auto next = inner_->read(frame);
        if (!next || *next != capture::ReadOutcome::kFrame) return next;
      }
      return capture::ReadOutcome::kFrame;
    }
  }
  Result<capture::ReadOutcome> skip() override { return inner_->skip(); }
  void stop() override { inner_->stop(); }
  std::string describe() const override { return "faulty " + inner_->describe(); }

 private:
  std::unique_ptr<capture::FrameSource> inner_;
  std::map<uint64_t, Fault> faults_;
  std::unique_ptr<Frame> held_;
  Image<uint8_t> previous_;  // the last frame's pixels (kProjectorSlip)
  bool slipping_ = false;
};

struct FrameCheck {
  uint64_t sequence;
  double rmse_mm, coverage, outliers;
  double confident_outliers;  // among pixels of confidence >= 0.25
};

// Each depth frame against the truth of its newest camera frame.
FrameCheck checkAgainstTruth(const decode::DepthFrame& f, const capture::GroundTruth& t) {
  capture::TruthComparisonOptions o;
  o.confidence = f.confidence.cview();
  o.confident_at = 0.25f;
  const capture::DepthError e = capture::compareWithTruth(f.depth.cview(), t, o);
  return {f.sequence, e.inliers ? e.rmse_mm : 1e9, e.coverageOfLit(), e.outlierFraction(),
          e.confident ? double(e.confident_outliers) / double(e.confident) : 0.0};
}

struct PipelineRun {
  pipeline::PipelineTotals totals;
  std::vector<FrameCheck> checks;
  std::vector<uint64_t> sequences;
  uint64_t latest_sequence = 0;  // the preview slot's frame once the pipeline has drained
};

// `truth_offset`: compare with the truth this many frames before the newest (1: the window's
// middle frame, the time a moving surface's depth is decoded for).
PipelineRun runPipeline(const Rig& rig, std::unique_ptr<capture::FrameSource> source,
                        capture::VirtualCamera* truth_source, pipeline::PipelineOptions options,
                        uint64_t truth_offset = 0) {
  PipelineRun run;
  std::mutex m;
  options.on_depth = [&](const decode::SharedDepthFrame& f) {
    auto truth = truth_source->truth(f->sequence - truth_offset);
    std::lock_guard<std::mutex> lock(m);
    run.sequences.push_back(f->sequence);
    if (truth) run.checks.push_back(checkAgainstTruth(*f, **truth));
  };
  auto pipe = pipeline::Pipeline::create(std::move(source), rig.calibration, options);
  EXPECT_TRUE(pipe.isOk()) << pipe.status().message();
  (*pipe)->start();
  while (!(*pipe)->finished()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  if (auto latest = (*pipe)->latest()) run.latest_sequence = latest->sequence;
  run.totals = (*pipe)->stop();
  return run;
}

TEST(Pipeline, EveryDepthFrameMatchesItsGroundTruth) {
  Rig rig;
  auto camera = rig.camera(kScene, 30, false, 60.0);
  capture::VirtualCamera* truth = camera.get();
  const PipelineRun run = runPipeline(rig, std::move(camera), truth, rig.options());
  const auto& t = run.totals;
  EXPECT_TRUE(t.accountsForEveryFrame());
  EXPECT_EQ(t.source_frames, 30u);
  EXPECT_EQ(t.depth_frames, 28u) << "every frame after the first two completes a window";
  EXPECT_EQ(t.window.filling_after_start, 2u);
  EXPECT_EQ(run.latest_sequence, 29u) << "the preview slot holds the newest depth frame";
  ASSERT_EQ(run.checks.size(), 28u);
  for (std::size_t i = 0; i < run.checks.size(); ++i) {
    const FrameCheck& c = run.checks[i];
    EXPECT_EQ(c.sequence, i + 2) << "in order";
    // The calibrated decode's bound for this period and depth (see test_metric_accuracy),
    // doubled for the half-resolution camera (half the disparity per millimetre).
    EXPECT_LE(c.rmse_mm, 2.0 * (3.0 * 0.1 * (rig.spec.period / 20.0) * 0.92 * 0.92 + 0.1))
        << c.sequence;
    EXPECT_GE(c.coverage, 0.9) << c.sequence;
    EXPECT_LE(c.outliers, 0.01) << c.sequence;
  }
}

TEST(Pipeline, SeveralWorkersDeliverEveryFrameInOrder) {
  // Three decode workers finish windows out of order; the fan-out must restore it.
  Rig rig;
  auto camera = rig.camera(kScene, 40, false, 60.0);
  capture::VirtualCamera* truth = camera.get();
  pipeline::PipelineOptions options = rig.options();
  options.workers = 3;
  const PipelineRun run = runPipeline(rig, std::move(camera), truth, options);
  EXPECT_TRUE(run.totals.accountsForEveryFrame());
  ASSERT_EQ(run.sequences.size(), 38u);
  for (std::size_t i = 0; i < run.sequences.size(); ++i) EXPECT_EQ(run.sequences[i], i + 2);
  for (const FrameCheck& c : run.checks) EXPECT_LE(c.outliers, 0.01) << c.sequence;
}

TEST(Pipeline, TemporalFilterLowersStaticNoiseAndIsOffByDefault) {
  Rig rig;
  auto plain_camera = rig.camera(kScene, 40, false, 60.0, 48);
  auto filtered_camera = rig.camera(kScene, 40, false, 60.0, 48);
  capture::VirtualCamera* t1 = plain_camera.get();
  capture::VirtualCamera* t2 = filtered_camera.get();
  EXPECT_EQ(rig.options().temporal_alpha, 0.0);
  pipeline::PipelineOptions filtered = rig.options();
  filtered.temporal_alpha = 0.2;
  const PipelineRun plain = runPipeline(rig, std::move(plain_camera), t1, rig.options());
  const PipelineRun smooth = runPipeline(rig, std::move(filtered_camera), t2, filtered);
  ASSERT_EQ(plain.checks.size(), smooth.checks.size());
  // An alpha of 0.2 averages about (2 - alpha) / alpha = 9 depth frames; consecutive sliding
  // windows share two of their three camera frames, so that is about 3 independent noise
  // samples: sqrt(3) = 1.7x less noise in theory; measured 1.45x (the gate passes the noisiest
  // pixels through unfiltered). Bound: 1.3x.
  const FrameCheck& a = plain.checks.back();
  const FrameCheck& b = smooth.checks.back();
  std::printf("temporal filter: depth rmse %.3f mm unfiltered, %.3f mm filtered (alpha 0.2)\n",
              a.rmse_mm, b.rmse_mm);
  EXPECT_LT(b.rmse_mm, a.rmse_mm / 1.3);
  EXPECT_GE(b.coverage, a.coverage - 0.01);
  EXPECT_LE(b.outliers, a.outliers + 0.001);
}

TEST(Pipeline, DroppedReorderedAndMislabelledFramesRestartTheWindowNeverGiveWrongDepth) {
  Rig rig;
  using F = FaultySource::Fault;
  // Frame 10 lost, 20/21 swapped, 30 of unknown pattern, 40 labelled with the wrong pattern.
  const std::map<uint64_t, F> faults = {
      {10, F::kDrop}, {20, F::kSwapWithNext}, {30, F::kUnknownPattern}, {40, F::kWrongPattern}};
  auto camera = rig.camera(kScene, 60, false, 60.0);
  capture::VirtualCamera* truth = camera.get();
  auto faulty = std::make_unique<FaultySource>(std::move(camera), faults);
  const PipelineRun run = runPipeline(rig, std::move(faulty), truth, rig.options());
  const auto& t = run.totals;
  EXPECT_TRUE(t.accountsForEveryFrame());
  EXPECT_EQ(t.source_frames, 59u) << "one frame never arrived";
  EXPECT_EQ(t.window.unknown_pattern, 1u);
  // 11 follows 9: gap; 21 arrives before 20: gap (21 after 19), then 20 after 21: gap, then 22
  // after 20: gap; 40 mislabelled: mismatch, then 41 after it: mismatch.
  EXPECT_EQ(t.window.restarts_gap, 4u);
  EXPECT_EQ(t.window.restarts_pattern, 2u);
  for (const FrameCheck& c : run.checks) {
    EXPECT_LE(c.outliers, 0.01) << "depth frame " << c.sequence << " is wrong";
    EXPECT_GE(c.coverage, 0.9) << c.sequence;
  }
  // No window spans a fault.
  for (uint64_t s : run.sequences) {
    for (uint64_t bad : {10u, 11u, 12u, 20u, 21u, 22u, 23u, 30u, 31u, 32u, 40u, 41u, 42u}) {
      EXPECT_NE(s, bad) << "window across a fault";
    }
  }
  EXPECT_EQ(t.depth_frames + t.window.fillingTotal() + t.window.unknown_pattern, t.source_frames);
}

// A free-running camera's count labels the frames; at frame 20 the projector shows a pattern
// twice, so from there every label is one pattern ahead of what the frame shows. Nothing in
// the sequence numbers says so. The self-check sees it in the frames, excludes the one frame
// before the shift is confirmed, realigns, and every depth frame after it is right again;
// without the check every depth frame after the slip is wrong.
TEST(Pipeline, TheSelfCheckCatchesAProjectorSlipThatTheCountCannotSee) {
  Rig rig;
  using F = FaultySource::Fault;
  constexpr uint64_t kSlip = 20;
  auto run = [&](bool self_check) {
    auto camera = rig.camera(kScene, 60, false, 60.0);
    capture::VirtualCamera* truth = camera.get();
    auto faulty = std::make_unique<FaultySource>(std::move(camera),
                                                 std::map<uint64_t, F>{{kSlip, F::kProjectorSlip}});
    pipeline::PipelineOptions o = rig.options();
    o.self_check = self_check;
    PipelineRun result;
    std::mutex m;
    o.on_depth = [&](const decode::SharedDepthFrame& f) {
      // Past the slip a frame shows what the rig rendered for the frame before it.
      auto t = truth->truth(f->sequence >= kSlip ? f->sequence - 1 : f->sequence);
      std::lock_guard<std::mutex> lock(m);
      result.sequences.push_back(f->sequence);
      if (t) result.checks.push_back(checkAgainstTruth(*f, **t));
    };
    auto pipe = pipeline::Pipeline::create(std::move(faulty), rig.calibration, o);
    EXPECT_TRUE(pipe.isOk()) << pipe.status().message();
    (*pipe)->start();
    while (!(*pipe)->finished()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    result.totals = (*pipe)->stop();
    return result;
  };
  const PipelineRun checked = run(true);
  EXPECT_TRUE(checked.totals.accountsForEveryFrame());
  EXPECT_TRUE(checked.totals.has_self_check);
  EXPECT_EQ(checked.totals.self_check.realignments, 1u);
  EXPECT_EQ(checked.totals.self_check.excluded, 1u);
  EXPECT_EQ(checked.totals.window.unknown_pattern, 1u) << "the excluded frame";
  std::size_t after = 0;
  for (const FrameCheck& c : checked.checks) {
    EXPECT_NE(c.sequence, kSlip) << "a window ending on the excluded frame";
    if (c.sequence > kSlip) ++after;
    EXPECT_LE(c.outliers, 0.02) << "depth frame " << c.sequence << " is wrong";
    EXPECT_GE(c.coverage, 0.85) << c.sequence;
  }
  EXPECT_EQ(after, 60 - kSlip - 3) << "windows restart after the excluded frame, then every one";

  const PipelineRun unchecked = run(false);
  std::size_t wrong = 0, past = 0;
  for (const FrameCheck& c : unchecked.checks) {
    if (c.sequence < kSlip + 2) continue;
    ++past;
    if (c.outliers > 0.2 || c.coverage < 0.5) ++wrong;
  }
  EXPECT_EQ(wrong, past) << "without the check, the slipped labels give wrong depth";
  std::printf(
      "projector slip at frame %llu: self-check excluded %llu frame, realigned %llu time, "
      "%zu later depth frames right; without it %zu of %zu later depth frames wrong\n",
      static_cast<unsigned long long>(kSlip),
      static_cast<unsigned long long>(checked.totals.self_check.excluded),
      static_cast<unsigned long long>(checked.totals.self_check.realignments), after, wrong, past);
}

// Software sync end to end: a camera running free at 57 fps beside a 60 Hz projector that also
// misses a vsync now and then. The frame matcher assigns patterns from the recorded flip times;
// every frame it assigns saw exactly that one pattern (checked against what the simulated
// exposure really integrated), the mixed ones are excluded, and every depth frame is right.
TEST(Pipeline, SoftwareSyncAssignsOnlyFramesThatSawOnePattern) {
  Rig rig;
  capture::PhotometricOptions ph;
  ph.exposure = 0.6;
  capture::FreeRunOptions fr;
  fr.display_hz = 60;
  fr.camera_fps = 57;
  fr.exposure_s = 0.004;
  fr.latency_s = 0.030;
  fr.camera_phase_s = 0.001;
  fr.missed_vsync_every = 25;
  fr.loop_frames = 6;
  fr.frame_limit = 171;
  fr.paced = false;
  sync::FlipTimeline timeline(4096);
  auto patterns = decode::generatePatternSet(rig.spec);
  ASSERT_TRUE(patterns);
  auto made = capture::FreeRunRig::create(
      rig.calibration, capture::parseSceneSpec(kScene).value(), ph, std::move(patterns.value()), fr,
      [&](uint64_t flip, int pattern, MonotonicTime t, bool missed) {
        timeline.publish({flip, pattern, t, missed});
      });
  ASSERT_TRUE(made) << made.status().message();
  capture::FreeRunRig* free_run = made->get();
  sync::MatchOptions m;
  m.latency_s = fr.latency_s;
  m.exposure_s = fr.exposure_s;
  m.timing_sigma_s = 0.5e-3;
  auto matcher = sync::FrameMatcher::create(m);
  ASSERT_TRUE(matcher);
  pipeline::TimelineAssigner assigner(timeline, std::move(matcher.value()));
  std::map<uint64_t, int> assigned;
  std::mutex am;
  pipeline::PipelineOptions o = rig.options();
  o.assign_patterns = [&](Frame& f) {
    assigner.assign(f);
    std::lock_guard<std::mutex> lock(am);
    assigned[f.info.sequence] = f.info.pattern_index;
  };
  std::vector<FrameCheck> checks;
  std::mutex cm;
  o.on_depth = [&](const decode::SharedDepthFrame& f) {
    auto t = free_run->truth(f->sequence);
    std::lock_guard<std::mutex> lock(cm);
    if (t) checks.push_back(checkAgainstTruth(*f, **t));
  };
  auto pipe = pipeline::Pipeline::create(std::move(made.value()), rig.calibration, o);
  ASSERT_TRUE(pipe.isOk()) << pipe.status().message();
  (*pipe)->start();
  while (!(*pipe)->finished()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const auto totals = (*pipe)->stop();
  EXPECT_TRUE(totals.accountsForEveryFrame());
  ASSERT_EQ(assigned.size(), 171u);
  int clean_assigned = 0, mixed_seen = 0;
  for (const auto& [sequence, pattern] : assigned) {
    const capture::ExposureContent c = free_run->content(sequence);
    if (c.share < 0.999) ++mixed_seen;
    if (pattern < 0) continue;
    EXPECT_EQ(pattern, c.pattern) << "frame " << sequence << " assigned the wrong pattern";
    EXPECT_GT(c.share, 0.999) << "frame " << sequence << " saw two patterns but was assigned";
    ++clean_assigned;
  }
  const auto stats = assigner.stats();
  using S = sync::MatchStatus;
  EXPECT_GT(stats.by_status[std::size_t(S::kMixed)], 10u);
  EXPECT_GT(
      stats.by_status[std::size_t(S::kDuplicate)] + stats.by_status[std::size_t(S::kUncertain)],
      0u);
  EXPECT_GT(clean_assigned, 80);
  EXPECT_GT(checks.size(), 40u);
  for (const FrameCheck& c : checks) {
    EXPECT_LE(c.outliers, 0.02) << "depth frame " << c.sequence << " is wrong";
    EXPECT_GE(c.coverage, 0.85) << c.sequence;
  }
  std::printf(
      "software sync, camera 57 fps free beside a 60 Hz projector missing a vsync every 25 "
      "flips: %d of 171 frames assigned (every one pure), %d frames really mixed, %llu "
      "matched as mixed, %llu uncertain, %llu duplicates; %zu depth frames, all right\n",
      clean_assigned, mixed_seen,
      static_cast<unsigned long long>(stats.by_status[std::size_t(S::kMixed)]),
      static_cast<unsigned long long>(stats.by_status[std::size_t(S::kUncertain)]),
      static_cast<unsigned long long>(stats.by_status[std::size_t(S::kDuplicate)]), checks.size());
}

TEST(Pipeline, StaticSceneKeepsEveryPixelsFringeOrderOver100Frames) {
  // The geometric method fixes each pixel's fringe order from the calibration, so a static
  // scene's depth cannot jump by a fringe period between frames (tens of mm here); what moves
  // is noise. Every pixel with depth in a frame is compared with its first depth.
  Rig rig;
  auto camera = rig.camera(kScene, 102, false, 60.0, 12);
  capture::VirtualCamera* truth_source = camera.get();
  Image<float> first(kWidth, kHeight);
  first.fill(std::numeric_limits<float>::quiet_NaN());
  uint64_t compared = 0, jumps = 0, frames = 0;
  pipeline::PipelineOptions options = rig.options();
  options.on_depth = [&](const decode::SharedDepthFrame& f) {
    ++frames;
    for (std::size_t i = 0; i < first.pixelCount(); ++i) {
      const float z = f->depth.data()[i];
      if (!std::isfinite(z)) continue;
      float& z0 = first.data()[i];
      if (!std::isfinite(z0)) {
        z0 = z;
        continue;
      }
      ++compared;
      // A fringe order change moves depth by a whole period of disparity: > 100 mm here.
      if (std::fabs(z - z0) > 25.0) ++jumps;
    }
  };
  auto pipe = pipeline::Pipeline::create(std::move(camera), rig.calibration, options);
  ASSERT_TRUE(pipe.isOk());
  (*pipe)->start();
  while (!(*pipe)->finished()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const auto t = (*pipe)->stop();
  (void)truth_source;
  EXPECT_EQ(frames, 100u);
  EXPECT_GT(compared, 100u * 20000u);
  EXPECT_EQ(jumps, 0u);
  EXPECT_TRUE(t.accountsForEveryFrame());
}

TEST(Pipeline, ACameraFasterThanTheDecoderLosesFramesOnlyWithCounts) {
  // 5000 fps outruns one worker on this machine; the ring rejects frames and says so, windows
  // restart at the gaps, and every depth frame that comes out is right.
  Rig rig;
  auto camera = rig.camera(kScene, 1200, true, 5000.0);
  capture::VirtualCamera* truth = camera.get();
  pipeline::PipelineOptions options = rig.options();
  options.ring_frames = 2;
  const PipelineRun run = runPipeline(rig, std::move(camera), truth, options);
  const auto& t = run.totals;
  EXPECT_TRUE(t.accountsForEveryFrame());
  EXPECT_EQ(t.source_frames, 1200u);
  EXPECT_GT(t.ring_full + t.pool_exhausted, 0u) << "expected the camera to outrun the decoder";
  EXPECT_GT(t.window.restarts_gap, 0u);
  for (const FrameCheck& c : run.checks) EXPECT_LE(c.outliers, 0.01) << c.sequence;
}

TEST(Pipeline, MovingSceneFlagsMotionAndStaysCloseToTheTruth) {
  // A head turning and nodding (the demo's motion: up to 1.3 degrees per frame), compared with
  // the truth of the window's middle frame. The motion rule removes the pixels whose newest
  // frame changed most since the same pattern one cycle earlier and scales down the
  // confidence of the rest by how much they changed: the depth a consumer keeps at confidence
  // >= 0.25 must have half the outliers it has without the rule. What is left is motion the
  // rule cannot tell from noise: the side of the nose changes depth by ~5 mm per frame here,
  // 0.12 rad of phase at this period, while three sigma of phase noise is 0.06-0.11 rad at
  // these fringe amplitudes (measured: 3.1% left of 6.1%). (The first window after a start
  // has no previous window, so the rule cannot run there; it is left out.)
  Rig rig;
  auto camera = rig.camera("head at=0,0,800 sway=4,12,0 period=60", 64, false, 60.0, 60);
  capture::VirtualCamera* truth = camera.get();
  pipeline::PipelineOptions without = rig.options();
  without.motion_rule = false;
  auto camera2 = rig.camera("head at=0,0,800 sway=4,12,0 period=60", 64, false, 60.0, 60);
  capture::VirtualCamera* truth2 = camera2.get();
  const PipelineRun ruled = runPipeline(rig, std::move(camera), truth, rig.options(), 1);
  const PipelineRun unruled = runPipeline(rig, std::move(camera2), truth2, without, 1);
  EXPECT_GT(ruled.totals.motion_rejected_pixels, 0u);
  ASSERT_EQ(ruled.checks.size(), unruled.checks.size());
  double worst = 0, worst_without = 0, worst_all = 0, coverage = 1;
  for (std::size_t i = 1; i < ruled.checks.size(); ++i) {
    worst = std::max(worst, ruled.checks[i].confident_outliers);
    worst_without = std::max(worst_without, unruled.checks[i].confident_outliers);
    worst_all = std::max(worst_all, ruled.checks[i].outliers);
    coverage = std::min(coverage, ruled.checks[i].coverage);
  }
  std::printf(
      "moving head: worst frame's outliers (> 5 mm) at confidence >= 0.25: %.4f with the motion "
      "rule, %.4f "
      "without; at any confidence %.4f; lowest coverage %.3f\n",
      worst, worst_without, worst_all, coverage);
  EXPECT_LE(worst, 0.04);
  EXPECT_GT(worst_without, 1.6 * worst) << "the rule must be what removes the motion errors";
  EXPECT_LE(worst_all, 0.07);
  EXPECT_GE(coverage, 0.8);
}

}  // namespace
}  // namespace fringe

namespace fringe {
namespace {

struct TrackedCase {
  const char* scene;
  double z_min, z_max;
  int frames;
};

struct TrackedSummary {
  double worst_outliers = 0, worst_rmse = 0, lowest_coverage = 1, mean_coverage = 0;
  uint64_t depth_frames = 0;
  pipeline::PipelineTotals totals;
};

// The tracked method at a fine period through the pipeline with two workers (windows linked
// across threads), every depth frame against the truth of its window's middle frame; the first
// `settle` frames (orders still being seeded by the marker) count for outliers only.
TrackedSummary runTracked(const TrackedCase& c, int workers, int settle) {
  Rig rig;
  rig.spec.method = decode::AbsoluteMethod::kTracked;
  rig.spec.period = 20.0;
  auto camera = rig.camera(c.scene, uint64_t(c.frames), false, 60.0, c.frames);
  capture::VirtualCamera* truth = camera.get();
  pipeline::PipelineOptions options = rig.options();
  options.decode.z_min = c.z_min;
  options.decode.z_max = c.z_max;
  options.workers = workers;
  options.split_windows = pipeline::PipelineOptions::WindowSplit::kWhole;  // windows linked across threads
  const PipelineRun run = runPipeline(rig, std::move(camera), truth, options, 0);
  TrackedSummary s;
  s.totals = run.totals;
  s.depth_frames = run.checks.size();
  double coverage_sum = 0;
  int counted = 0;
  for (std::size_t i = 0; i < run.checks.size(); ++i) {
    const FrameCheck& f = run.checks[i];
    s.worst_outliers = std::max(s.worst_outliers, f.outliers);
    if (int(i) < settle) continue;
    s.worst_rmse = std::max(s.worst_rmse, f.rmse_mm);
    s.lowest_coverage = std::min(s.lowest_coverage, f.coverage);
    coverage_sum += f.coverage;
    ++counted;
  }
  s.mean_coverage = counted ? coverage_sum / counted : 0;
  return s;
}

TEST(Pipeline, TrackedMethodCarriesFineFringeOrdersThroughMotionAndNeverGuessesOne) {
  // Period 20 against the geometric method's ~90 here, compared with the truth of each window's
  // newest frame (the instant the motion compensation decodes for): the head turning before a
  // wall (the spatial unwrapping joins the two where they meet without a shadow; the votes of
  // the previous frame split them again), a sphere moving 3 mm/frame sideways and 1 mm/frame
  // towards the camera before a wall, and an object crossing in front of a face at 9 mm/frame.
  // A wrong fringe order is tens of millimetres off: the outlier bound (> 5 mm) says no order
  // was guessed.
  const TrackedCase cases[] = {
      {"plane at=0,0,1000; head at=0,0,800 sway=4,12,0 period=60", 680, 1030, 40},
      {"plane at=0,0,1000; sphere r=120 at=-60,0,850 vel=3,0,-1", 700, 1030, 40},
      {"plane at=0,0,1000; head at=0,0,820; sphere r=50 at=-220,0,700 vel=9,0,0", 620, 1030, 40},
  };
  for (const TrackedCase& c : cases) {
    const TrackedSummary s = runTracked(c, 2, 6);
    std::printf(
        "tracked, %s: %llu depth frames (%llu windows failed); worst outliers %.5f, worst RMSE "
        "%.3f mm, coverage of lit pixels lowest %.3f mean %.3f\n",
        c.scene, static_cast<unsigned long long>(s.depth_frames),
        static_cast<unsigned long long>(s.totals.decode_failed), s.worst_outliers, s.worst_rmse,
        s.lowest_coverage, s.mean_coverage);
    EXPECT_TRUE(s.totals.accountsForEveryFrame()) << c.scene;
    EXPECT_LE(s.worst_outliers, 0.002) << c.scene;
    // Every window decodes but possibly the first: it has no motion reference, and where the
    // wall and a moving sphere are still one region there a step runs through, it is refused.
    EXPECT_LE(s.totals.decode_failed, 1u) << c.scene;
    EXPECT_EQ(s.depth_frames + s.totals.decode_failed, uint64_t(c.frames - 2)) << c.scene;
    EXPECT_GE(s.mean_coverage, 0.8) << c.scene;
    EXPECT_LE(s.worst_rmse, 0.3) << c.scene;
  }
}

TEST(Pipeline, TrackedWindowsOnSeveralWorkersDecodeAsOneWorkerDoes) {
  // Each tracked window's fringe orders come from the window before it, which another worker
  // may still be decoding: the link between them must hand over exactly that window's
  // coordinates, so three workers give the same depth, bit for bit, as one; and so does one
  // decoder whose windows are split across three threads (the default for tracked).
  Rig rig;
  rig.spec.method = decode::AbsoluteMethod::kTracked;
  rig.spec.period = 20.0;
  const char* scene = "plane at=0,0,1000; sphere r=120 at=-60,0,850 vel=3,0,-1";
  std::map<int, int> tracked;  // regions ordered by tracking, per worker count
  using Split = pipeline::PipelineOptions::WindowSplit;
  auto depths = [&](int workers, Split split = Split::kWhole) {
    auto camera = rig.camera(scene, 10, false, 60.0, 10);
    pipeline::PipelineOptions options = rig.options();
    options.decode.z_min = 700;
    options.decode.z_max = 1030;
    options.workers = workers;
    options.split_windows = split;
    const int key = split == Split::kSplit ? -workers : workers;
    std::map<uint64_t, std::vector<float>> out;
    std::mutex m;
    options.on_depth = [&](const decode::SharedDepthFrame& f) {
      std::lock_guard<std::mutex> lock(m);
      out[f->sequence].assign(f->depth.data(), f->depth.data() + f->depth.pixelCount());
      tracked[key] += f->tracked_regions;
    };
    auto pipe = pipeline::Pipeline::create(std::move(camera), rig.calibration, options);
    EXPECT_TRUE(pipe.isOk()) << pipe.status().message();
    (*pipe)->start();
    while (!(*pipe)->finished()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    EXPECT_TRUE((*pipe)->stop().accountsForEveryFrame());
    return out;
  };
  const auto one = depths(1), three = depths(3), split = depths(3, Split::kSplit);
  // 8 windows; the first, without a motion reference, may be refused (the sphere and the wall
  // one region there): the same ones whatever the workers.
  ASSERT_GE(one.size(), 7u);
  ASSERT_EQ(three.size(), one.size());
  ASSERT_EQ(split.size(), one.size());
  EXPECT_GT(tracked[3], 0) << "no window took its orders from the one before";
  EXPECT_EQ(tracked[3], tracked[1]);
  EXPECT_EQ(tracked[-3], tracked[1]);
  for (const auto& [sequence, depth] : one) {
   for (const auto* others : {&three, &split}) {
    const auto& other = others->at(sequence);
    uint64_t differ = 0, valid = 0;
    for (std::size_t i = 0; i < depth.size(); ++i) {
      valid += std::isfinite(depth[i]);
      const bool same = std::isnan(depth[i]) ? std::isnan(other[i]) : depth[i] == other[i];
      differ += !same;
    }
    EXPECT_EQ(differ, 0u) << "frame " << sequence << (others == &split ? " (split)" : " (three decoders)");
    EXPECT_GT(valid, 50000u) << "frame " << sequence;
   }
  }
}

TEST(Pipeline, TrackedWindowsThroughLostFramesGiveNoWrongDepth) {
  // Frames lost on the way (one, then two in a row, then one): windows restart at the gaps, the
  // tracked chain goes on across them (a window after a gap has no prior: test_order_chain) and
  // every depth frame that comes out is right. The losses are injected, not raced for, so the
  // test means the same under a sanitizer as on a fast machine (the ring's own drops under a
  // fast camera: ACameraFasterThanTheDecoderLosesFramesOnlyWithCounts).
  Rig rig;
  rig.spec.method = decode::AbsoluteMethod::kTracked;
  rig.spec.period = 20.0;
  using F = FaultySource::Fault;
  const std::map<uint64_t, F> lost = {{9, F::kDrop}, {16, F::kDrop}, {17, F::kDrop}, {25, F::kDrop}};
  auto camera = rig.camera("plane at=0,0,1000; sphere r=120 at=-60,0,850 vel=3,0,-1", 34, false,
                           60.0, 12);
  capture::VirtualCamera* truth = camera.get();
  auto faulty = std::make_unique<FaultySource>(std::move(camera), lost);
  pipeline::PipelineOptions options = rig.options();
  options.decode.z_min = 700;
  options.decode.z_max = 1030;
  options.workers = 2;
  const PipelineRun run = runPipeline(rig, std::move(faulty), truth, options);
  EXPECT_TRUE(run.totals.accountsForEveryFrame());
  EXPECT_EQ(run.totals.source_frames, 30u);
  EXPECT_EQ(run.totals.window.restarts_gap, 3u);
  EXPECT_GT(run.checks.size(), 10u);
  for (const FrameCheck& c : run.checks) EXPECT_LE(c.outliers, 0.01) << c.sequence;
}

}  // namespace
}  // namespace fringe
