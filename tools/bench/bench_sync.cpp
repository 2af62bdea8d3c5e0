// `fringe bench sync`: what frame<->pattern matching and the image self-check cost per camera
// frame on the pipeline's framer thread, next to the full three-phase decode of the same frames
// (the work that thread feeds, the seed's plain algorithm as Fringe runs it), and what the sync
// controller's message decoder costs per message. Allocations per call are counted: the 60 fps
// loop must not allocate.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "../fringe/args.h"
#include "../fringe/commands.h"
#include "../fringe/option_checks.h"
#include "allocation_counter.h"
#include "bench_stats.h"
#include "fringe/core/clock.h"
#include "fringe/core/frame.h"
#include "fringe/decode/decoder.h"
#include "fringe/decode/pattern_check.h"
#include "fringe/sync/flip_timeline.h"
#include "fringe/sync/frame_matcher.h"
#include "fringe/sync/protocol.h"

namespace fringe::tools {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::vector<Frame> threePhaseFrames(int w, int h, int count) {
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<Frame> frames;
  for (int t = 0; t < count; ++t) {
    Frame f = makeFrame(w, h, 8);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const double a = 100 + 30 * std::sin(0.01 * x + 0.013 * y);
        const double phi = 2 * kPi * x / 24.0 + 0.02 * t;
        const double v = a + 70 * std::cos(phi + 2 * kPi * (t % 3) / 3.0) + noise(rng);
        f.pixels8.data()[std::size_t(y) * std::size_t(w) + std::size_t(x)] =
            uint8_t(std::clamp(std::lround(v), 0L, 255L));
      }
    }
    f.info.pattern_count = 3;
    f.info.sequence = uint64_t(t);
    frames.push_back(std::move(f));
  }
  return frames;
}

// What `fringe bench sync` measures; ranges in check().
struct SyncBenchOptions {
  int frames = 60;  // camera frames per measurement
  std::vector<std::string> check() const {
    std::vector<std::string> problems;
    checkRange(problems, "frames", frames, 6, 100000);
    return problems;
  }
};

}  // namespace

int benchSync(int argc, char** argv) {
  ArgParser p("bench sync", "[--frames N]",
              "Per-frame cost of the image self-check and of frame<->pattern matching on the\n"
              "framer thread, next to a full three-phase decode of the same frames; per-message\n"
              "cost of the sync controller's protocol decoder; heap allocations per call.");
  SyncBenchOptions o;
  p.bind("frames", o.frames, "N", "frames per measurement");
  if (const auto code = parseCommandLine(p, "bench sync", argc, argv, false)) return *code;
  if (auto problems = o.check(); !problems.empty())
    return reportFailure("bench sync", invalidArgument(joinProblems(problems)));
  for (const auto& [w, h] : std::vector<std::pair<int, int>>{{640, 480}, {1280, 1024}}) {
    std::vector<Frame> frames = threePhaseFrames(w, h, 6);
    auto check = decode::PatternSelfCheck::create(w, h, decode::PatternCheckOptions{});
    if (!check) return reportFailure("bench sync", check.status());
    std::vector<double> check_ms;
    check_ms.reserve(std::size_t(o.frames));
    const uint64_t allocations_before = bench::heapAllocations();
    for (int i = 0; i < o.frames; ++i) {
      Frame& f = frames[std::size_t(i % 6)];
      f.info.pattern_index = i % 3;
      Stopwatch sw;
      check->check(f);
      check_ms.push_back(sw.elapsedMs());
    }
    const double allocations =
        double(bench::heapAllocations() - allocations_before) / double(o.frames);
    decode::DecodeOptions options;
    options.orientation = decode::FringeOrientation::kVertical;
    options.direction = decode::ShiftDirection::kForward;
    decode::ThreePhaseDecoder decoder(options);
    const decode::FrameTriplet<uint8_t> triplet = {
        frames[0].pixels8.cview(), frames[1].pixels8.cview(), frames[2].pixels8.cview()};
    std::vector<double> decode_ms;
    for (int i = 0; i < std::max(6, o.frames / 6); ++i) {
      Stopwatch sw;
      const Status s = decoder.decode(triplet);
      decode_ms.push_back(sw.elapsedMs());
      if (!s.isOk()) return reportFailure("bench sync", s);
    }
    const double c = median(check_ms), d = median(decode_ms);
    std::printf(
        "%4dx%-4d  self-check %7.3f ms/frame (%llu confirmed of %d, %.1f allocations/frame)"
        "   Fringe three-phase decode %7.3f ms/frame   (the check costs %.1f%% of a decode)\n",
        w, h, c, static_cast<unsigned long long>(check->stats().confirmed), o.frames, allocations,
        d, d > 0 ? 100.0 * c / d : 0.0);
    std::fflush(stdout);
  }
  // The matcher against a full timeline: one lookup per camera frame.
  sync::FlipTimeline timeline(1024);
  for (uint64_t k = 0; k < 1024; ++k) {
    timeline.publish(
        {k, int(k % 3), MonotonicTime(std::chrono::nanoseconds(int64_t(k) * 16666667)), false});
  }
  sync::MatchOptions mo;
  mo.exposure_s = 0.004;
  auto matcher = sync::FrameMatcher::create(mo);
  if (!matcher) return reportFailure("bench sync", matcher.status());
  const int lookups = 100000;
  uint64_t assigned = 0;
  const uint64_t match_alloc_before = bench::heapAllocations();
  Stopwatch sw;
  for (int i = 0; i < lookups; ++i) {
    const int64_t frame = 100 + i % 900;
    const auto m = matcher->match(
        timeline, MonotonicTime(std::chrono::nanoseconds(frame * 16666667 + 6000000)));
    assigned +=
        m.status == sync::MatchStatus::kAssigned || m.status == sync::MatchStatus::kDuplicate;
  }
  const double match_us = sw.elapsedMs() * 1e3 / lookups;
  const double match_alloc = double(bench::heapAllocations() - match_alloc_before) / lookups;
  // The protocol decoder, per message.
  auto bytes = sync::encodeMessage(
      {FRINGE_SYNC_PROTOCOL_VERSION, FRINGE_SYNC_EVENT_VSYNC, 0, 7, 123456789, 0});
  uint64_t ok = 0, sum = 0;
  Stopwatch dw;
  for (int i = 0; i < 1000000; ++i) {
    bytes[4] = uint8_t(i);  // a different message each time: nothing to hoist out of the loop
    fringe_sync_message m{};
    ok += fringe_sync_decode(bytes.data(), bytes.size(), &m) == FRINGE_SYNC_OK;
    sum += m.sequence + m.time_us;
  }
  const double decode_ns = dw.elapsedMs() * 1e6 / 1e6;
  std::printf(
      "frame matcher   %7.3f us/frame against a 1024-flip timeline (%.1f allocations/frame,"
      " %llu of %d found their flip)\n",
      match_us, match_alloc, static_cast<unsigned long long>(assigned), lookups);
  std::printf("protocol decode %7.1f ns/message (%llu decoded, checksum %llu)\n", decode_ns,
              static_cast<unsigned long long>(ok), static_cast<unsigned long long>(sum % 1000));
  return 0;
}

}  // namespace fringe::tools
