// `fringe bench decode`: per-stage timings of Fringe's decoder on synthetic captures, with the
// seed's algorithm and OpenCV contrib's structured_light in the same run, on one core.
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../fringe/args.h"
#include "../fringe/command_table.h"
#include "../fringe/commands.h"
#include "../fringe/option_checks.h"
#include "allocation_counter.h"
#include "baselines.h"
#include "bench_stats.h"
#include "bench_support.h"
#include "fringe/capture/synthetic_fringes.h"
#include "fringe/capture/v4l2_camera.h"
#include "fringe/capture/virtual_camera.h"
#include "fringe/capture/virtual_rig.h"
#include "fringe/core/clock.h"
#include "fringe/decode/decoder.h"
#include "fringe/decode/metric_decoder.h"
#include "fringe/decode/order_track.h"
#include "fringe/decode/simd.h"
#include "fringe/io/depth_recorder.h"
#include "fringe/io/opencv_codecs.h"
#include "fringe/pipeline/pipeline.h"
#include "fringe/render/preview_window.h"

namespace fringe::tools {
namespace {

struct Row {
  std::string size, method;
  std::map<std::string, double> stages;  // ms, medians
  double total_ms = 0.0;
  std::string note;
};

void printRow(const Row& r, bool json) {
  if (json) {
    nlohmann::json j = {{"bench", "decode"},
                        {"size", r.size},
                        {"method", r.method},
                        {"total_ms", r.total_ms},
                        {"fps", r.total_ms > 0 ? 1000.0 / r.total_ms : 0.0}};
    for (const auto& [k, v] : r.stages) j[k + "_ms"] = v;
    if (!r.note.empty()) j["note"] = r.note;
    std::printf("%s\n", j.dump().c_str());
    return;
  }
  std::ostringstream stages;
  stages.setf(std::ios::fixed);
  stages.precision(2);
  for (const auto& [k, v] : r.stages) stages << k << " " << v << "  ";
  if (r.total_ms > 0 || !r.stages.empty()) {
    if (r.total_ms > 0) {
      std::printf("%-10s %-16s total %9.2f ms %9.1f fps   %s%s\n", r.size.c_str(), r.method.c_str(),
                  r.total_ms, 1000.0 / r.total_ms, stages.str().c_str(), r.note.c_str());
    } else {
      std::printf("%-10s %-16s %s%s\n", r.size.c_str(), r.method.c_str(), stages.str().c_str(),
                  r.note.c_str());
    }
  } else {
    std::printf("%-10s %-16s %s\n", r.size.c_str(), r.method.c_str(), r.note.c_str());
  }
  std::fflush(stdout);
}

Row timeFringe(const std::string& size, const char* name, const capture::SyntheticCapture& cap,
               decode::UnwrapMode mode, int repeats) {
  decode::DecodeOptions options;
  options.unwrap.mode = mode;
  options.orientation = decode::FringeOrientation::kVertical;  // as a live pipeline is configured
  options.direction = decode::ShiftDirection::kForward;
  decode::ThreePhaseDecoder decoder(options);
  const decode::FrameTriplet<uint8_t> frames = {cap.frames8[0].cview(), cap.frames8[1].cview(),
                                                cap.frames8[2].cview()};
  std::map<std::string, std::vector<double>> samples;
  std::vector<double> totals;
  for (int i = 0; i < repeats + 1; ++i) {
    Stopwatch sw;
    const Status status = decoder.decode(frames);
    const double total = sw.elapsedMs();
    if (!status.isOk()) return {size, name, {}, 0.0, "failed: " + status.message()};
    if (i == 0) continue;  // the first call sizes the buffers
    const auto& t = decoder.result().timings;
    samples["wrap"].push_back(t.wrap_ms);
    samples["analyse"].push_back(t.analyse_ms);
    if (mode == decode::UnwrapMode::kQuality) samples["rank"].push_back(t.quality_ms);
    samples["unwrap"].push_back(t.unwrap_ms);
    samples["depth+cloud"].push_back(t.depth_ms);
    totals.push_back(total);
  }
  Row r{size, name, {}, median(totals), ""};
  for (auto& [k, v] : samples) r.stages[k] = median(v);
  std::ostringstream note;
  note << "points " << decoder.result().cloud_size;
  r.note = note.str();
  return r;
}

// Calibrated decoding of each absolute method's set, rendered by the virtual rig on one smooth
// surface every method can decode (a 0.8 m sphere filling the view, 0.95-1.35 m); the
// geometric method gets the finest period that covers that window.

Status benchMetric(const std::string& size, int w, int h, int repeats, bool json) {
  const decode::RigCalibration rig = decode::defaultVirtualRig(w, h);
  auto scene = capture::parseSceneSpec("sphere r=400 at=0,0,1350 albedo=0.9");
  if (!scene) return scene.status();
  capture::PhotometricOptions photometric;
  photometric.exposure = 0.6;
  auto made = capture::VirtualRig::create(rig, *scene, photometric);
  if (!made) return made.status();
  const double z_min = 920.0, z_max = 1380.0;
  const double geometric_period = std::ceil(
      1.05 * decode::geometricPeriodFor(rig, decode::FringeOrientation::kVertical, z_min, z_max));
  for (decode::AbsoluteMethod method :
       {decode::AbsoluteMethod::kGeometric, decode::AbsoluteMethod::kTracked, decode::AbsoluteMethod::kMarker,
        decode::AbsoluteMethod::kGrayCode, decode::AbsoluteMethod::kMultiFrequency}) {
    decode::MetricDecodeOptions options;
    options.patterns.method = method;
    options.patterns.period =
        method == decode::AbsoluteMethod::kGeometric ? geometric_period : 20.0;
    options.z_min = z_min;
    options.z_max = z_max;
    decode::MetricDecoder decoder;
    Stopwatch prepare_timer;
    FRINGE_RETURN_IF_ERROR(decoder.prepare(rig, options));
    const double prepare_ms = prepare_timer.elapsedMs();
    auto patterns = decode::generatePatternSet(decoder.options().patterns);
    if (!patterns) return patterns.status();
    std::vector<Image<uint8_t>> frames;
    for (const auto& pattern : *patterns) {
      frames.emplace_back(w, h);
      FRINGE_RETURN_IF_ERROR((*made)->render(0, pattern.cview(), frames.back().view()));
    }
    std::vector<ImageView<const uint8_t>> views;
    for (const auto& f : frames) views.push_back(f.cview());
    std::map<std::string, std::vector<double>> samples;
    std::vector<double> totals;
    for (int i = 0; i < repeats + 1; ++i) {
      Stopwatch sw;
      FRINGE_RETURN_IF_ERROR(decoder.decode(views));
      const double total = sw.elapsedMs();
      if (i == 0) continue;
      const auto& t = decoder.result().timings;
      samples["wrap"].push_back(t.wrap_ms);
      if (method == decode::AbsoluteMethod::kGeometric) {
        samples["depth+cloud"].push_back(t.triangulate_ms);
      } else {
        samples["order"].push_back(t.order_ms);
        samples["triangulate"].push_back(t.triangulate_ms);
        samples["cloud"].push_back(t.cloud_ms);
      }
      totals.push_back(total);
    }
    Row r{size, std::string("metric-") + decode::toString(method), {}, median(totals), ""};
    for (auto& [k, v] : samples) r.stages[k] = median(v);
    std::ostringstream note;
    note << "frames " << frames.size() << "  period " << options.patterns.period << "  points "
         << decoder.result().cloud_size;
    note.setf(std::ios::fixed);
    note.precision(0);
    note << "  (prepare " << prepare_ms << " ms)";
    r.note = note.str();
    printRow(r, json);
  }
  return Status::ok();
}

// The tracked method as the live pipeline runs it: a stream of sliding windows (a depth frame
// per camera frame) of the sphere moving 2 mm/frame sideways and 1 mm/frame away, each window
// with its motion reference and the previous window's orders, on one decoder.
Status benchTrackedStream(const std::string& size, int w, int h, int repeats, bool json) {
  const decode::RigCalibration rig = decode::defaultVirtualRig(w, h);
  auto scene = capture::parseSceneSpec("sphere r=400 at=0,0,1350 vel=2,0,1 albedo=0.9");
  if (!scene) return scene.status();
  capture::PhotometricOptions photometric;
  photometric.exposure = 0.6;
  auto made = capture::VirtualRig::create(rig, *scene, photometric);
  if (!made) return made.status();
  decode::MetricDecodeOptions options;
  options.patterns.method = decode::AbsoluteMethod::kTracked;
  options.patterns.period = 20.0;
  options.z_min = 920.0;
  options.z_max = 1420.0;
  decode::MetricDecoder decoder;
  FRINGE_RETURN_IF_ERROR(decoder.prepare(rig, options));
  decode::SequentialOrderTrack track;
  decoder.setOrderTrack(&track);
  auto patterns = decode::generatePatternSet(decoder.options().patterns);
  if (!patterns) return patterns.status();
  const int frame_count = repeats + 4;  // the first window only primes the stream
  std::vector<Image<uint8_t>> frames;
  for (int f = 0; f < frame_count; ++f) {
    frames.emplace_back(w, h);
    FRINGE_RETURN_IF_ERROR((*made)->render(f, (*patterns)[std::size_t(f % 3)].cview(), frames.back().view()));
  }
  std::vector<double> totals, wraps, orders, depths;
  std::vector<ImageView<const uint8_t>> views(3);
  std::size_t tracked = 0;
  for (int newest = 3; newest < frame_count; ++newest) {
    for (int k = newest - 2; k <= newest; ++k) views[std::size_t(k % 3)] = frames[std::size_t(k)].cview();
    Stopwatch sw;
    FRINGE_RETURN_IF_ERROR(decoder.decode(views, frames[std::size_t(newest)].cview(),
                                          frames[std::size_t(newest - 3)].cview(), uint64_t(newest)));
    const double total = sw.elapsedMs();
    if (newest == 3) continue;
    const auto& t = decoder.result().timings;
    totals.push_back(total);
    wraps.push_back(t.wrap_ms);
    orders.push_back(t.order_ms);
    depths.push_back(t.triangulate_ms);
    tracked += decoder.result().tracked_regions;
  }
  Row r{size, "metric-tracked-stream", {}, median(totals), ""};
  r.stages["wrap+motion"] = median(wraps);
  r.stages["order"] = median(orders);
  r.stages["depth+cloud"] = median(depths);
  std::ostringstream note;
  note << "windows " << totals.size() << "  tracked regions " << tracked << "  points "
       << decoder.result().cloud_size;
  r.note = note.str();
  printRow(r, json);
  return Status::ok();
}

// What `fringe bench decode` measures; ranges in check().
struct DecodeBenchOptions {
  std::vector<std::pair<int, int>> sizes = {{640, 480}, {1280, 1024}, {1920, 1080}};
  int repeat = 21;  // timed runs per Fringe measurement
  bool json = false;
  bool no_opencv = false, no_seed = false, no_pin = false;
  bool calib = false, calib_only = false;
  std::vector<std::string> check() const {
    std::vector<std::string> problems;
    checkRange(problems, "repeat", repeat, 1, 10000);
    return problems;
  }
};

}  // namespace

int benchDecode(int argc, char** argv) {
  ArgParser p(
      "bench decode", "[options]",
      "Times the full decode (wrapped phase, quality ranking, unwrapping, depth and point\n"
      "cloud) on synthetic fringe captures (a sphere on a plane, period 24 px, 1 grey level\n"
      "of noise), one thread pinned to one core, next to the seed's algorithm and OpenCV\n"
      "contrib's structured_light in the same run. Medians of --repeat runs. Also times the\n"
      "wrapped-phase kernel on every SIMD target against the double-precision reference.\n"
      "Benchmarks print figures; the tests check correctness.");
  DecodeBenchOptions o;
  bindSizes(p, o.sizes);
  p.bind("repeat", o.repeat, "N", "timed runs per Fringe measurement (baselines run fewer)");
  p.bindFlag("json", o.json, "one JSON object per line instead of the table");
  p.bindFlag("no-opencv", o.no_opencv, "skip the OpenCV contrib baseline");
  p.bindFlag("no-seed", o.no_seed, "skip the seed-algorithm baseline");
  p.bindFlag("no-pin", o.no_pin, "do not pin the process to one CPU core");
  p.bindFlag("calib", o.calib,
             "also time calibrated (metric) decoding of each absolute method on the virtual rig");
  p.bindFlag("calib-only", o.calib_only, "time only the calibrated decoding (implies --calib)");
  if (const auto code = parseCommandLine(p, "bench decode", argc, argv, false)) return *code;
  if (auto problems = o.check(); !problems.empty())
    return reportFailure("bench", invalidArgument(joinProblems(problems)));
  const std::vector<std::pair<int, int>>& sizes = o.sizes;
  const bool json = o.json;
  const int repeat = o.repeat;
  if (!o.no_pin) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(sched_getcpu() >= 0 ? sched_getcpu() : 0, &set);
    sched_setaffinity(0, sizeof(set), &set);
  }
  cv::setNumThreads(1);
  const std::string best_target = decode::activeSimdTarget();
  if (!json) {
    std::printf(
        "fringe bench decode: one thread%s, SIMD target %s, synthetic sphere, period 24 px, "
        "noise 1 DN, medians of %d\n",
        o.no_pin ? "" : " pinned to one core", best_target.c_str(), repeat);
  }

  for (const auto& [w, h] : sizes) {
    const std::string size = std::to_string(w) + "x" + std::to_string(h);
    capture::SyntheticOptions scene;
    scene.width = w;
    scene.height = h;
    scene.period_pixels = 24.0;
    scene.shape = capture::SyntheticShape::kSphere;
    if (o.calib || o.calib_only) {
      Status status = benchMetric(size, w, h, repeat, json);
      if (status.isOk()) status = benchTrackedStream(size, w, h, repeat, json);
      if (!status.isOk()) return reportFailure("bench", status);
      if (o.calib_only) continue;
    }
    auto cap = capture::renderSyntheticFringes(scene);
    if (!cap) return reportFailure("bench", cap.status());

    const Row quality =
        timeFringe(size, "fringe-quality", *cap, decode::UnwrapMode::kQuality, repeat);
    printRow(quality, json);
    const Row fast = timeFringe(size, "fringe-fast", *cap, decode::UnwrapMode::kFast, repeat);
    printRow(fast, json);

    const int baseline_repeats = std::max(1, std::min(repeat, w * h > 1000000 ? 3 : 5));
    Row seed{size, "seed-baseline", {}, 0.0, ""};
    if (!o.no_seed) {
      std::vector<double> wrap, unwrap, depth, total;
      std::size_t points = 0;
      for (int i = 0; i < baseline_repeats; ++i) {
        const auto t = bench::runSeedBaseline(cap->frames8[0].data(), cap->frames8[1].data(),
                                              cap->frames8[2].data(), w, h, 0.1f, 130.0f, 24.0f);
        wrap.push_back(t.wrap_ms);
        unwrap.push_back(t.unwrap_ms);
        depth.push_back(t.depth_ms);
        total.push_back(t.total_ms);
        points = t.points;
      }
      seed.stages = {
          {"wrap", median(wrap)}, {"unwrap", median(unwrap)}, {"depth+cloud", median(depth)}};
      seed.total_ms = median(total);
      seed.note = "points " + std::to_string(points);
      printRow(seed, json);
    }
    Row opencv{size, "opencv-contrib", {}, 0.0, ""};
    if (!o.no_opencv) {
      std::vector<double> phase, unwrap, total;
      for (int i = 0; i < std::min(baseline_repeats, 3); ++i) {
        const auto t = bench::runOpenCvBaseline(cap->frames8[0].data(), cap->frames8[1].data(),
                                                cap->frames8[2].data(), w, h, int(w / 24), false);
        if (!t.ok) {
          opencv.note = "failed: " + t.error.substr(0, 200);
          break;
        }
        phase.push_back(t.phase_ms);
        unwrap.push_back(t.unwrap_ms);
        total.push_back(t.total_ms);
      }
      if (!total.empty()) {
        opencv.stages = {{"phase", median(phase)}, {"unwrap", median(unwrap)}};
        opencv.total_ms = median(total);
        opencv.note = "(phase map + unwrap only: no depth or cloud)";
      }
      printRow(opencv, json);
    }

    auto ratio = [](const Row& a, const Row& b) {
      return a.total_ms > 0 && b.total_ms > 0 ? b.total_ms / a.total_ms : 0.0;
    };
    if (json) {
      nlohmann::json j = {{"bench", "decode"},
                          {"size", size},
                          {"ratios",
                           {{"quality_vs_opencv", ratio(quality, opencv)},
                            {"quality_vs_seed", ratio(quality, seed)},
                            {"fast_vs_opencv", ratio(fast, opencv)},
                            {"fast_vs_seed", ratio(fast, seed)}}}};
      std::printf("%s\n", j.dump().c_str());
    } else {
      std::printf(
          "%-10s speed-up         fringe-quality: %.1fx opencv-contrib, %.1fx seed;  "
          "fringe-fast: %.1fx opencv-contrib, %.1fx seed\n",
          size.c_str(), ratio(quality, opencv), ratio(quality, seed), ratio(fast, opencv),
          ratio(fast, seed));
    }

    // The wrapped-phase kernel alone on every SIMD target, and the double reference.
    Image<float> phase(w, h), modulation(w, h);
    Image<uint8_t> texture(w, h), state(w, h);
    const decode::WrapOutputs out{phase.view(), modulation.view(), texture.view(), state.view()};
    const decode::FrameTriplet<uint8_t> frames = {cap->frames8[0].cview(), cap->frames8[1].cview(),
                                                  cap->frames8[2].cview()};
    const decode::WrapParams params;
    Row kernel{size, "wrap-kernel", {}, 0.0, ""};
    for (const std::string& target : decode::availableSimdTargets()) {
      if (!decode::selectSimdTarget(target).isOk()) continue;
      std::vector<double> t;
      for (int i = 0; i < repeat; ++i) {
        Stopwatch sw;
        (void)decode::wrapPhase(frames, params, out);
        t.push_back(sw.elapsedMs());
      }
      kernel.stages[target] = median(t);
    }
    (void)decode::selectSimdTarget("auto");
    std::vector<double> t;
    for (int i = 0; i < 3; ++i) {
      Stopwatch sw;
      (void)decode::wrapPhaseReference(frames, params, out);
      t.push_back(sw.elapsedMs());
    }
    kernel.stages["reference-double"] = median(t);
    kernel.note = "(ms per frame for each SIMD target)";
    printRow(kernel, json);
  }
  return 0;
}

int runBench(int argc, char** argv) {
  static const Command kBenchmarks[] = {
      {"decode", "the decoder per stage on synthetic captures, beside the seed and OpenCV contrib",
       benchDecode},
      {"pipeline", "the live pipeline on the virtual rig at camera rate: fps, drops, latency",
       benchPipeline},
      {"record", "the MCAP recorder's throughput per depth-frame size", benchRecord},
      {"preview", "the live preview's frame time under Xvfb + Mesa", benchPreview},
      {"capture", "the V4L2/libcamera backends' per-frame work on a driver buffer", benchCapture},
      {"sync", "what sync adds to the framer thread per camera frame", benchSync},
      {"calibrate", "corner detection and the camera and projector fits", benchCalibration},
      {"startup", "how long fringe takes to start, with and without the codecs plugin",
       benchStartup},
  };
  const CommandTable table{
      "fringe bench",
      "Usage: fringe bench <benchmark> [options]   (fringe bench <benchmark> --help)\n\n"
      "Benchmarks print figures; the tests check correctness.\n\nBenchmarks:\n",
      "", "benchmark", kBenchmarks};
  return dispatch(table, argc, argv);
}

}  // namespace fringe::tools
