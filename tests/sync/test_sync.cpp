// The pattern sequence (which pattern at which projector frame) and the flip timeline the
// projector publishes to: lookups by frame and by time, the latest-N policy when a reader
// falls behind, and a reader thread running against the publisher.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <random>
#include <thread>

#include "fringe/sync/clock_sync.h"
#include "fringe/sync/exposure_guidance.h"
#include "fringe/sync/flip_timeline.h"
#include "fringe/sync/frame_matcher.h"
#include "fringe/sync/latency.h"
#include "fringe/sync/pattern_sequence.h"

namespace fringe::sync {
namespace {

ProjectorFlip flipAt(uint64_t frame, int pattern, int64_t time_ns) {
  ProjectorFlip f;
  f.frame = frame;
  f.pattern = pattern;
  f.time = MonotonicTime(std::chrono::nanoseconds(time_ns));
  return f;
}

TEST(PatternSequence, CyclesThePatternsHoldingEachForItsFrames) {
  auto one = PatternSequence::create(3);
  ASSERT_TRUE(one);
  std::vector<int> got;
  for (uint64_t k = 0; k < 7; ++k) got.push_back(one->patternAt(k));
  EXPECT_EQ(got, (std::vector<int>{0, 1, 2, 0, 1, 2, 0}));
  auto held = PatternSequence::create(3, 2);
  ASSERT_TRUE(held);
  got.clear();
  for (uint64_t k = 0; k < 8; ++k) got.push_back(held->patternAt(k));
  EXPECT_EQ(got, (std::vector<int>{0, 0, 1, 1, 2, 2, 0, 0}));
  EXPECT_EQ(held->period(), 6u);
  // Far into a long session the sequence does not drift (no float arithmetic).
  EXPECT_EQ(held->patternAt(6ull * 1000000007ull + 5), 2);
  EXPECT_FALSE(PatternSequence::create(0));
  EXPECT_FALSE(PatternSequence::create(3, 0));
  EXPECT_FALSE(PatternSequence::create(3, 65));
  EXPECT_NE(PatternSequence::create(0).status().message().find("at least one pattern"),
            std::string::npos);
}

TEST(FlipTimeline, FindsFlipsByFrameAndByTime) {
  FlipTimeline timeline(8);
  EXPECT_FALSE(timeline.latest());
  EXPECT_FALSE(timeline.onScreenAt(MonotonicTime(std::chrono::nanoseconds(5))));
  // 60 Hz flips with one missed vsync between frames 3 and 4 (frame numbers count flips).
  const int64_t t[] = {1000, 17667, 34333, 51000, 84333, 101000};
  for (int k = 0; k < 6; ++k) timeline.publish(flipAt(uint64_t(k), k % 3, t[k]));
  EXPECT_EQ(timeline.published(), 6u);
  EXPECT_EQ(timeline.latest()->frame, 5u);
  EXPECT_EQ(timeline.at(4)->time.time_since_epoch().count(), 84333);
  EXPECT_FALSE(timeline.at(6));
  // What was on screen at a time: the last flip at or before it.
  auto onScreen = [&](int64_t ns) {
    return timeline.onScreenAt(MonotonicTime(std::chrono::nanoseconds(ns)));
  };
  EXPECT_FALSE(onScreen(999)) << "before the first flip";
  EXPECT_EQ(onScreen(1000)->frame, 0u);
  EXPECT_EQ(onScreen(60000)->frame, 3u) << "the missed vsync kept frame 3 on screen";
  EXPECT_EQ(onScreen(84332)->frame, 3u);
  EXPECT_EQ(onScreen(999999)->frame, 5u);
}

TEST(FlipTimeline, KeepsTheLatestNAndTellsALateReaderWhatItLost) {
  FlipTimeline timeline(4);
  for (int k = 0; k < 10; ++k) timeline.publish(flipAt(uint64_t(k), k % 3, 1000 * k));
  EXPECT_FALSE(timeline.at(5)) << "overwritten";
  EXPECT_EQ(timeline.at(6)->pattern, 0);
  std::vector<ProjectorFlip> out;
  out.reserve(16);
  // A reader that last saw frame 2 asks from 3: frames 3..5 are gone, 6..9 come back.
  EXPECT_EQ(timeline.readSince(3, out), 6u);
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(out.front().frame, 6u);
  EXPECT_EQ(out.back().frame, 9u);
  // Up to date: nothing new, nothing lost.
  EXPECT_EQ(timeline.readSince(10, out), 6u);
  EXPECT_TRUE(out.empty());
  // A reader's vector never grows past what it reserved.
  std::vector<ProjectorFlip> small;
  small.reserve(2);
  timeline.readSince(0, small);
  EXPECT_EQ(small.size(), 2u);
  EXPECT_EQ(small[0].frame, 6u);
  EXPECT_EQ(small.capacity(), 2u);
}

TEST(FlipTimeline, AReaderThreadSeesEveryFlipInOrderWhileThePublisherRuns) {
  FlipTimeline timeline(256);
  constexpr uint64_t kFlips = 200000;
  std::atomic<bool> done{false};
  uint64_t seen = 0, lost = 0, out_of_order = 0;
  std::thread reader([&] {
    std::vector<ProjectorFlip> out;
    out.reserve(64);
    uint64_t next = 0;
    while (next < kFlips) {
      // Read `done` first: an empty read after it means the publisher really has finished.
      const bool finished = done.load();
      const uint64_t oldest = timeline.readSince(next, out);
      if (oldest > next) {
        lost += oldest - next;
        next = oldest;
      }
      for (const ProjectorFlip& f : out) {
        out_of_order += f.frame != next || f.pattern != int(f.frame % 3);
        next = f.frame + 1;
        ++seen;
      }
      if (out.empty() && finished) break;
    }
  });
  for (uint64_t k = 0; k < kFlips; ++k) timeline.publish(flipAt(k, int(k % 3), int64_t(k)));
  done.store(true);
  reader.join();
  EXPECT_EQ(out_of_order, 0u);
  EXPECT_EQ(seen + lost, kFlips) << "every flip either read or counted as lost";
}

// ---- Frame <-> pattern matching by time ----------------------------------------------------

namespace matching {

constexpr int64_t kMs = 1000000;
constexpr int64_t kPeriod = 16666667;       // 60 Hz projector
constexpr int64_t kFirstFlip = 1000 * kMs;  // the first flip at t = 1 s
constexpr int64_t kLatency = 25 * kMs;      // display-to-camera latency

MonotonicTime at(int64_t ns) {
  return MonotonicTime(std::chrono::nanoseconds(ns));
}

MatchOptions options(double exposure_s = 0.008) {
  MatchOptions o;
  o.latency_s = double(kLatency) * 1e-9;
  o.exposure_s = exposure_s;
  o.timing_sigma_s = 0.5e-3;
  o.min_confidence = 0.999;
  return o;
}

// Flips of frames [0, count) at 60 Hz, pattern k % 3; `late` delays frame `late_frame` and all
// after it by one period (a missed vsync).
void publishFlips(FlipTimeline& timeline, uint64_t count, int64_t missed_after = -1) {
  for (uint64_t k = 0; k < count; ++k) {
    int64_t t = kFirstFlip + int64_t(k) * kPeriod;
    if (missed_after >= 0 && int64_t(k) > missed_after) t += kPeriod;
    timeline.publish(flipAt(k, int(k % 3), t));
  }
}

// The camera timestamp whose exposure starts `into_ms` after flip k is seen.
MonotonicTime cameraTime(uint64_t k, double into_ms) {
  return at(kFirstFlip + int64_t(k) * kPeriod + kLatency + int64_t(into_ms * 1e6));
}

TEST(FrameMatcher, AssignsEachFrameThePatternOnScreenDuringItsExposure) {
  FlipTimeline timeline(64);
  publishFlips(timeline, 10);
  auto matcher = FrameMatcher::create(options());
  ASSERT_TRUE(matcher);
  std::vector<int> patterns;
  std::vector<uint64_t> frames;
  for (uint64_t k = 0; k < 6; ++k) {
    const PatternMatch m = matcher->match(timeline, cameraTime(k, 4.0));
    EXPECT_EQ(m.status, MatchStatus::kAssigned) << k;
    EXPECT_GT(m.confidence, 0.999);
    EXPECT_NEAR(m.margin_before_s, 0.004, 1e-6);
    EXPECT_NEAR(m.margin_after_s, 0.016666667 - 0.004 - 0.008, 1e-6);
    patterns.push_back(m.assignedPattern());
    frames.push_back(m.projector_frame);
  }
  EXPECT_EQ(patterns, (std::vector<int>{0, 1, 2, 0, 1, 2}));
  EXPECT_EQ(frames, (std::vector<uint64_t>{0, 1, 2, 3, 4, 5}));
}

TEST(FrameMatcher, MarksLateAndBorderlineFramesInsteadOfGuessing) {
  FlipTimeline timeline(64);
  publishFlips(timeline, 10);
  auto matcher = FrameMatcher::create(options());
  ASSERT_TRUE(matcher);
  // 5 ms late: the 8 ms exposure runs 0.33 ms into the next pattern.
  PatternMatch late = matcher->match(timeline, cameraTime(0, 9.0));
  EXPECT_EQ(late.status, MatchStatus::kMixed);
  EXPECT_EQ(late.assignedPattern(), -1);
  EXPECT_LT(late.margin_after_s, 0);
  // 1 ms from the next flip: 2 sigma, confidence 0.977 < 0.999.
  PatternMatch close = matcher->match(timeline, cameraTime(1, 7.6667));
  EXPECT_EQ(close.status, MatchStatus::kUncertain);
  EXPECT_NEAR(close.confidence, 0.977, 0.002);
  EXPECT_EQ(close.assignedPattern(), -1);
  EXPECT_EQ(close.pattern, 1) << "reported, not assigned";
  // 2 ms from it (4 sigma): assigned.
  PatternMatch clear = matcher->match(timeline, cameraTime(2, 6.6667));
  EXPECT_EQ(clear.status, MatchStatus::kAssigned);
  EXPECT_EQ(clear.assignedPattern(), 2);
  // Just after a flip (0.3 ms in) is as uncertain as just before one.
  PatternMatch early = matcher->match(timeline, cameraTime(3, 0.3));
  EXPECT_EQ(early.status, MatchStatus::kUncertain);
}

TEST(FrameMatcher, ADoubledFrameAndAMissedVsyncAreDuplicatesNotNewPatterns) {
  FlipTimeline timeline(64);
  publishFlips(timeline, 10, /*missed_after=*/3);  // frame 4 shown one period late
  auto matcher = FrameMatcher::create(options(0.002));
  ASSERT_TRUE(matcher);
  // A camera at 120 Hz with 2 ms exposures sees each pattern twice.
  EXPECT_EQ(matcher->match(timeline, cameraTime(0, 3.0)).status, MatchStatus::kAssigned);
  const PatternMatch second = matcher->match(timeline, cameraTime(0, 11.3));
  EXPECT_EQ(second.status, MatchStatus::kDuplicate);
  EXPECT_EQ(second.assignedPattern(), -1);
  EXPECT_EQ(matcher->match(timeline, cameraTime(1, 3.0)).assignedPattern(), 1);
  // Projector frame 3 stays on screen two periods: the camera frame in its second period
  // saw pattern 0 again, not pattern 1.
  matcher->reset();
  EXPECT_EQ(matcher->match(timeline, cameraTime(3, 4.0)).assignedPattern(), 0);
  const PatternMatch repeat = matcher->match(timeline, cameraTime(4, 4.0));
  EXPECT_EQ(repeat.status, MatchStatus::kDuplicate);
  EXPECT_EQ(repeat.projector_frame, 3u);
  const PatternMatch after = matcher->match(timeline, cameraTime(5, 4.0));
  EXPECT_EQ(after.assignedPattern(), 1);  // projector frame 4, shown one period late
  EXPECT_EQ(after.projector_frame, 4u);
}

TEST(FrameMatcher, ADroppedCameraFrameDoesNotShiftTheFramesAfterIt) {
  FlipTimeline timeline(64);
  publishFlips(timeline, 10);
  auto matcher = FrameMatcher::create(options());
  ASSERT_TRUE(matcher);
  std::vector<int> got;
  for (uint64_t k : {0, 1, 3, 4, 5})
    got.push_back(matcher->match(timeline, cameraTime(k, 4.0)).assignedPattern());
  EXPECT_EQ(got, (std::vector<int>{0, 1, 0, 1, 2}));
}

TEST(FrameMatcher, WaitsForTheNextFlipAndSaysWhenTheTimelineNoLongerReaches) {
  FlipTimeline timeline(8);
  publishFlips(timeline, 3);
  auto matcher = FrameMatcher::create(options());
  ASSERT_TRUE(matcher);
  EXPECT_EQ(matcher->match(timeline, cameraTime(2, 4.0)).status, MatchStatus::kPending);
  timeline.publish(flipAt(3, 0, kFirstFlip + 3 * kPeriod));
  EXPECT_EQ(matcher->match(timeline, cameraTime(2, 4.0)).assignedPattern(), 2);
  EXPECT_EQ(matcher->match(timeline, at(kFirstFlip - kMs)).status, MatchStatus::kNoProjectorData);
  // 20 more flips: the first ones are overwritten in the 8-flip ring.
  for (uint64_t k = 4; k < 24; ++k)
    timeline.publish(flipAt(k, int(k % 3), kFirstFlip + int64_t(k) * kPeriod));
  matcher->reset();
  EXPECT_EQ(matcher->match(timeline, cameraTime(5, 4.0)).status, MatchStatus::kNoProjectorData);
  EXPECT_EQ(matcher->match(timeline, cameraTime(20, 4.0)).assignedPattern(), 20 % 3);
}

// Patterns held for two vsyncs each (--hold 2): the projector flips to the same pattern at
// every other vsync. A 16 ms exposure across that inner flip still saw one pattern; a second
// frame under the same held pattern is a duplicate.
TEST(FrameMatcher, APatternHeldOverSeveralVsyncsIsOneInterval) {
  FlipTimeline timeline(64);
  for (uint64_t k = 0; k < 12; ++k) {
    timeline.publish(flipAt(k, int((k / 2) % 3), kFirstFlip + int64_t(k) * kPeriod));
  }
  auto matcher = FrameMatcher::create(options(0.016));
  ASSERT_TRUE(matcher);
  std::vector<int> patterns;
  for (uint64_t pair = 0; pair < 5; ++pair) {
    // Exposure from 8 ms into the first vsync of the pair to 8 ms into the second.
    const PatternMatch m = matcher->match(timeline, cameraTime(2 * pair, 8.3));
    EXPECT_EQ(m.status, MatchStatus::kAssigned) << pair;
    EXPECT_EQ(m.projector_frame, 2 * pair) << "the run's first flip";
    EXPECT_NEAR(m.margin_after_s, 2 * 0.016666667 - 0.0083 - 0.016, 1e-6);
    patterns.push_back(m.assignedPattern());
  }
  EXPECT_EQ(patterns, (std::vector<int>{0, 1, 2, 0, 1}));
  auto fast = FrameMatcher::create(options(0.004));
  ASSERT_TRUE(fast);
  EXPECT_EQ(fast->match(timeline, cameraTime(4, 4.0)).assignedPattern(), 2);
  EXPECT_EQ(fast->match(timeline, cameraTime(5, 4.0)).status, MatchStatus::kDuplicate);
  EXPECT_EQ(fast->match(timeline, cameraTime(6, 4.0)).assignedPattern(), 0);
}

TEST(FrameMatcher, RejectsOptionsThatMakeNoSense) {
  MatchOptions o = options();
  o.timing_sigma_s = 0;
  EXPECT_FALSE(FrameMatcher::create(o));
  o = options();
  o.min_confidence = 1.0;
  EXPECT_NE(FrameMatcher::create(o).status().message().find("minimum confidence"),
            std::string::npos);
  o = options(-1);
  EXPECT_FALSE(FrameMatcher::create(o));
}

// A device clock 80 ppm fast, 3.2 s behind the host, pinged every 100 ms over a link with
// random, asymmetric delays; its VSYNC edges go onto the host clock through the estimate and
// the camera frames are matched against them.
TEST(ClockSync, RecoversOffsetAndDriftAndKeepsMatchingExactOverAMinute) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> delay(0.15e-3, 1.5e-3);
  const double drift = 80e-6, offset = 3.2;
  auto device_us = [&](double host_s) {
    return uint64_t(std::llround((host_s - offset) * (1 + drift) * 1e6));
  };
  auto host = [](double s) {
    return MonotonicTime(std::chrono::nanoseconds(int64_t(std::llround(s * 1e9))));
  };
  ClockSync sync(256, 0.5, 4);
  EXPECT_FALSE(sync.estimate().valid);
  double worst_offset_error = 0;
  for (int i = 0; i < 600; ++i) {
    const double sent = 10.0 + 0.1 * i;
    const double there = sent + delay(rng);
    const double back = there + delay(rng);
    sync.add({host(sent), host(back), device_us(there)});
    if (i >= 50) {
      const ClockEstimate e = sync.estimate();
      const double error = double((e.toHost(device_us(sent)) - host(sent)).count()) * 1e-9;
      worst_offset_error = std::max(worst_offset_error, std::fabs(error));
    }
  }
  const ClockEstimate e = sync.estimate();
  ASSERT_TRUE(e.valid);
  EXPECT_EQ(e.samples, 128);
  EXPECT_NEAR(e.drift_ppm, 80.0, 5.0) << "the device runs 80 ppm fast";
  EXPECT_LT(worst_offset_error, 0.5e-3);
  EXPECT_GT(e.uncertainty_s, 0.1e-3);
  EXPECT_LT(e.uncertainty_s, 1e-3);

  // The device's VSYNC edges at 60 Hz, on the host clock through the estimate.
  FlipTimeline timeline(256);
  for (uint64_t k = 0; k < 200; ++k) {
    const double true_host = 70.0 + double(k) / 60.0;
    timeline.publish(
        flipAt(k, int(k % 3), e.toHost(device_us(true_host)).time_since_epoch().count()));
  }
  MatchOptions o = options();
  o.latency_s = 0.0;
  auto matcher = FrameMatcher::create(o);
  ASSERT_TRUE(matcher);
  for (uint64_t k = 0; k + 1 < 200; ++k) {
    const PatternMatch m = matcher->match(timeline, host(70.0 + double(k) / 60.0 + 0.004));
    ASSERT_EQ(m.assignedPattern(), int(k % 3)) << "frame " << k;
  }
}

TEST(SequenceUnwrapper, CarriesThirtyTwoBitCountersOnAcrossTheirWrap) {
  SequenceUnwrapper u;
  EXPECT_EQ(u.unwrap(0xFFFFFFFDu), 0xFFFFFFFDull);
  EXPECT_EQ(u.unwrap(0xFFFFFFFFu), 0xFFFFFFFFull);
  EXPECT_EQ(u.unwrap(0u), 0x100000000ull);
  EXPECT_EQ(u.unwrap(5u), 0x100000005ull);
  EXPECT_EQ(u.unwrap(3u), 0x100000003ull) << "a late, older value steps back";
  u.reset();
  EXPECT_EQ(u.unwrap(7u), 7u);
}

}  // namespace matching

}  // namespace
}  // namespace fringe::sync

namespace fringe::sync {
namespace {

TEST(ExposureGuidance, SaysHowManyFramesAreCleanAndWarnsWhereItMatters) {
  ExposurePlan plan;  // 60 Hz, one pattern per vsync, 8 ms, sigma 0.5 ms, free running
  ExposureAdvice a = adviseExposure(plan);
  EXPECT_NEAR(a.pattern_s, 1.0 / 60, 1e-9);
  EXPECT_NEAR(a.clean_share, (1.0 / 60 - 0.008 - 2 * 3.1 * 0.5e-3) * 60, 1e-6);
  ASSERT_FALSE(a.warnings.empty()) << "33% clean frames deserves a warning";
  EXPECT_NE(a.warnings[0].find("--hold 2"), std::string::npos);
  bool dlp = false;
  for (const auto& n : a.notes) dlp = dlp || n.find("colour wheel") != std::string::npos;
  EXPECT_TRUE(dlp) << "8 ms is not a whole number of display periods";
  // Patterns held two vsyncs, a 30 fps camera triggered from VSYNC exposing one display period:
  // no warning, no DLP note. Free running, the same plan leaves only 40% of frames clean.
  plan.hold = 2;
  plan.camera_fps = 30;
  plan.exposure_s = 1.0 / 60;
  plan.free_running = false;
  a = adviseExposure(plan);
  EXPECT_TRUE(a.warnings.empty());
  for (const auto& n : a.notes) EXPECT_EQ(n.find("colour wheel"), std::string::npos) << n;
  plan.free_running = true;
  a = adviseExposure(plan);
  EXPECT_NEAR(a.clean_share, 0.407, 0.01);
  EXPECT_FALSE(a.warnings.empty());
  plan.free_running = false;
  // A camera slower than the patterns misses some; a longer exposure than a pattern mixes all.
  plan.hold = 1;
  plan.camera_fps = 50;
  plan.exposure_s = 0.020;
  a = adviseExposure(plan);
  bool slower = false, longer = false;
  for (const auto& w : a.warnings) {
    slower = slower || w.find("slower than the patterns change") != std::string::npos;
    longer = longer || w.find("longer than a pattern is shown") != std::string::npos;
  }
  EXPECT_TRUE(slower);
  EXPECT_TRUE(longer);
}

// Flashes of 10 vsyncs at 60 Hz seen by a 59 fps camera with a 4 ms exposure and a 37.5 ms
// latency, brightness from the exposure's white share plus noise.
TEST(LatencyEstimate, RecoversTheLatencyFromFlashesAndSaysWhenItCannot) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.5);
  auto at = [](double s) { return MonotonicTime(std::chrono::nanoseconds(int64_t(s * 1e9))); };
  std::vector<FlashFlip> flips;
  for (int k = 0; k < 600; ++k) flips.push_back({at(1.0 + k / 60.0), (k / 10) % 2 == 1});
  auto white_share = [&](double a, double b) {
    double covered = 0;
    for (int k = 0; k + 1 < 600; ++k) {
      if (!flips[std::size_t(k)].white) continue;
      const double from = 1.0 + k / 60.0, to = 1.0 + (k + 1) / 60.0;
      covered += std::max(0.0, std::min(b, to) - std::max(a, from));
    }
    return covered / (b - a);
  };
  auto frames_for = [&](double fps, double phase) {
    std::vector<FlashFrame> frames;
    for (int s = 0; s < int(8 * fps); ++s) {
      const double t = 1.05 + phase + s / fps;
      frames.push_back(
          {at(t), 20 + 200 * white_share(t - 0.0375, t - 0.0375 + 0.004) + noise(rng)});
    }
    return frames;
  };
  LatencyOptions o;
  o.exposure_s = 0.004;
  auto e = estimateLatency(frames_for(59.0, 0.0), flips, o);
  ASSERT_TRUE(e) << e.status().message();
  EXPECT_NEAR(e->latency_s, 0.0375, 0.0002);
  EXPECT_GT(e->edges_measured, 3);
  EXPECT_LT(e->spread_s, 0.001);
  EXPECT_NEAR(e->black, 20, 2);
  EXPECT_NEAR(e->white, 220, 2);
  // A camera locked to the display in a phase where no exposure straddles an edge: bounded
  // only, and said so.
  auto locked = estimateLatency(frames_for(60.0, 0.0092), flips, o);
  ASSERT_FALSE(locked);
  EXPECT_NE(locked.status().message().find("no camera frame was exposed across a flash edge"),
            std::string::npos);
  // A camera that does not see the projector.
  std::vector<FlashFrame> dark = frames_for(59.0, 0.0);
  for (auto& f : dark) f.brightness = 20 + noise(rng) * 0.01;
  auto blind = estimateLatency(dark, flips, o);
  ASSERT_FALSE(blind);
  EXPECT_NE(blind.status().message().find("does not see the flashes"), std::string::npos);
  EXPECT_FALSE(estimateLatency({}, flips, o));
}

}  // namespace
}  // namespace fringe::sync
