// `fringe demo`: the virtual rig as a live 60 fps camera through the real-time pipeline,
// recorded to one MCAP take; `fringe demo --still`: one synthetic capture decoded with the
// uncalibrated decoder and compared with the truth.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>

#include "args.h"
#include "camera_options.h"
#include "commands.h"
#include "fringe/capture/free_run_rig.h"
#include "fringe/capture/image_sequence.h"
#include "fringe/capture/recording_source.h"
#include "fringe/capture/synthetic_fringes.h"
#include "fringe/capture/truth_comparison.h"
#include "fringe/capture/virtual_camera.h"
#include "fringe/core/stop_signal.h"
#include "fringe/io/atomic_file.h"
#include "fringe/io/calibration_file.h"
#include "fringe/io/recording.h"
#include "fringe/io/writers.h"
#include "fringe/pipeline/pipeline.h"
#include "fringe/pipeline/runner.h"
#include "fringe/pipeline/timeline_assigner.h"
#include "fringe/render/preview_window.h"
#include "fringe/render/projector_window.h"
#include "fringe/sync/exposure_guidance.h"
#include "fringe/sync/flip_timeline.h"
#include "fringe/sync/hardware_flips.h"
#include "fringe/sync/pattern_sequence.h"
#include "fringe/sync/usb_link.h"
#include "live_options.h"
#include "option_checks.h"
#include "preview_options.h"
#include "sync_options.h"

namespace fringe::tools {
namespace {

// --NAME WxH into `width` and `height` (the default --help shows is theirs).
void bindSize(ArgParser& p, const std::string& name, int& width, int& height,
              const std::string& help) {
  p.bindWith(name, "WxH", help, std::to_string(width) + "x" + std::to_string(height),
             [&width, &height, name](const std::string& text) {
               auto size = parseSize(text);
               if (!size) return invalidArgument("--" + name + ": " + size.status().message());
               width = size->first;
               height = size->second;
               return Status::ok();
             });
}

// `fringe demo`'s options, bound to these fields: the pipeline's (live_options.h), the virtual
// camera's, and with --sync software the free-running rig's and the frame matcher's.
struct DemoOptions {
  LiveOptions live;
  std::string output = "fringe-demo";
  double seconds = 3.0;  // how long the camera runs
  double fps = 60.0;
  int width = 640, height = 480;  // the built-in rig scaled to this (no --calib)
  std::string scene = kDefaultLiveScene;
  std::string calib;
  int loop = 60;  // frames rendered ahead and replayed
  // Unset (no --method): pipeline::defaultLiveMethod for the rig and the scene's window.
  decode::AbsoluteMethod method = pipeline::kDefaultLiveMethod;
  capture::PhotometricOptions photometric;  // --noise: its read noise
  bool software_sync = false;
  bool export_frames = false;
  // Software sync: the virtual projector (display_hz, latency_s, flip_jitter_s,
  // missed_vsync_every; the rest comes from the options above, see freeRun()), the matcher
  // (its latency: the rig's unless --sync-latency-ms), and the camera's phase (unset: the
  // phase that centres each exposure in a pattern, as a lucky free-running camera would be).
  capture::FreeRunOptions free_run;
  sync::MatchOptions match = defaultMatchOptions();
  std::optional<double> camera_phase_s;

  uint64_t frameLimit() const { return uint64_t(std::llround(seconds * fps)); }
  capture::FreeRunOptions freeRun() const;
  std::vector<std::string> check() const;
};

capture::FreeRunOptions DemoOptions::freeRun() const {
  capture::FreeRunOptions fr = free_run;
  fr.camera_fps = fps;
  fr.exposure_s = match.exposure_s;
  fr.loop_frames = loop;
  fr.frame_limit = frameLimit();
  // Centred: (exposure start - latency) half the spare time after a flip.
  const double period_s = 1.0 / fr.display_hz;
  fr.camera_phase_s =
      camera_phase_s.value_or(std::fmod((period_s - fr.exposure_s) / 2 + fr.latency_s, period_s));
  return fr;
}

std::vector<std::string> DemoOptions::check() const {
  std::vector<std::string> problems = photometric.check();
  auto add = [&problems](std::vector<std::string> more) {
    for (auto& problem : more) problems.push_back(std::move(problem));
  };
  checkRange(problems, "seconds", seconds, 0.05, 86400.0);
  checkRange(problems, "fps", fps, 1.0, 1000.0);
  checkRange(problems, "loop", loop, 3, 10000);
  if (software_sync) {
    add(freeRun().check());
    add(match.check());
  }
  return problems;
}

}  // namespace

int runStillDemo(int argc, char** argv) {
  // Bound below: the scene's options are SyntheticOptions' (its defaults, its check()), the
  // unwrapping mode the decode job's.
  capture::SyntheticOptions scene;
  DecodeJob job;
  std::string out = "fringe-demo-still";
  ArgParser p(
      "demo --still", "[-o DIR] [options]",
      "Renders three fringe images of a synthetic scene (a sphere on a plane, sensor noise\n"
      "included), writes them to DIR/capture/, decodes them into DIR/ exactly as `fringe\n"
      "decode` would, and compares the unwrapped phase with the scene's true phase.");
  p.bind("output", out, "DIR", "output folder");
  p.alias('o', "output");
  p.bindWith("scene", "NAME", "plane, sphere, steps or two-objects", capture::toString(scene.shape),
             [&scene](const std::string& text) {
               auto shape = capture::parseSyntheticShape(text);
               if (!shape) return shape.status();
               scene.shape = *shape;
               return Status::ok();
             });
  bindSize(p, "size", scene.width, scene.height, "camera resolution");
  p.bind("noise", scene.noise_sigma, "SIGMA", "sensor noise, grey levels");
  p.bindChoice<decode::UnwrapMode>(
      "unwrap", job.options.unwrap.mode,
      {{"quality", decode::UnwrapMode::kQuality}, {"fast", decode::UnwrapMode::kFast}},
      "spatial unwrapping mode");
  if (const auto code = parseCommandLine(p, "demo --still", argc, argv, false)) return *code;
  Status status;
  const auto problems = scene.check();
  if (!problems.empty()) return reportFailure("demo", invalidArgument(joinProblems(problems)));

  auto capture = capture::renderSyntheticFringes(scene);
  if (!capture) return reportFailure("demo", capture.status());
  const std::string capture_dir = (std::filesystem::path(out) / "capture").string();
  status = io::prepareOutputDirectory(capture_dir);
  if (!status.isOk()) return reportFailure("demo", status);

  job.output_dir = out;
  std::array<io::LoadedImage, 3> frames;
  for (int k = 0; k < 3; ++k) {
    const std::string name =
        (std::filesystem::path(capture_dir) / ("phase" + std::to_string(k + 1) + ".png")).string();
    status = io::writePng8(name, capture->frames8[std::size_t(k)].cview(), scene.width, 1);
    if (!status.isOk()) return reportFailure("demo", status);
    job.inputs.push_back(name);
    io::LoadedImage& f = frames[std::size_t(k)];
    f.width = scene.width;
    f.height = scene.height;
    f.luma8 = std::move(capture->frames8[std::size_t(k)]);
  }
  std::printf(
      "rendered %s scene %dx%d (noise %.1f grey levels) -> %s/phase1.png phase2.png phase3.png\n",
      capture::toString(scene.shape), scene.width, scene.height, scene.noise_sigma,
      capture_dir.c_str());
  status = decodeAndWrite(job, frames);
  if (!status.isOk()) return reportFailure("demo", status);

  // Compare with the truth: read back the phase map just written, remove the arbitrary
  // per-region offset (spatial unwrapping is relative) and count pixels off by a fringe.
  auto phase = io::readExr((std::filesystem::path(out) / "phase.exr").string());
  if (phase && !phase->channels.empty()) {
    const auto& u = phase->channels[0].second;
    double offset_sum = 0.0;
    uint64_t n = 0, wrong = 0, lit = 0;
    for (std::size_t i = 0; i < u.size(); ++i) {
      const float t = capture->true_phase.data()[i];
      if (!std::isnan(t)) ++lit;
      if (std::isnan(u[i]) || std::isnan(t)) continue;
      offset_sum += double(u[i]) - double(t);
      ++n;
    }
    const double turns = n ? std::round(offset_sum / double(n) / (2.0 * M_PI)) : 0.0;
    double sq = 0.0;
    for (std::size_t i = 0; i < u.size(); ++i) {
      const float t = capture->true_phase.data()[i];
      if (std::isnan(u[i]) || std::isnan(t)) continue;
      const double e = double(u[i]) - double(t) - turns * 2.0 * M_PI;
      if (std::fabs(e) > M_PI) ++wrong;
      sq += e * e;
    }
    std::printf(
        "against the truth: %.1f%% of lit pixels decoded, phase RMS error %.4f rad, "
        "%llu pixel%s off by a fringe\n",
        lit ? 100.0 * double(n) / double(lit) : 0.0, n ? std::sqrt(sq / double(n)) : 0.0,
        static_cast<unsigned long long>(wrong), wrong == 1 ? "" : "s");
  }
  std::printf(
      "outputs: %s/cloud.ply mesh.obj depth.exr phase.exr depth.png texture.png "
      "depth-preview.png report.json\n",
      out.c_str());
  return 0;
}

int runDemo(int argc, char** argv) {
  for (int i = 0; i < argc; ++i) {
    if (std::string(argv[i]) == "--still") {
      std::vector<char*> rest;
      for (int k = 0; k < argc; ++k) {
        if (k != i) rest.push_back(argv[k]);
      }
      return runStillDemo(int(rest.size()), rest.data());
    }
  }
  DemoOptions o;
  pipeline::PipelineOptions& options = o.live.pipeline;
  o.photometric.exposure = 0.6;
  ArgParser p(
      "demo", "[-o DIR] [options]",
      "The virtual projector-camera rig as a live camera: a head turning and nodding, the\n"
      "projector cycling the live method's three patterns one per frame (tracked: 20 px fringes\n"
      "whose orders are carried from frame to frame; geometric where the camera cannot resolve\n"
      "them), the camera at --fps paced by a virtual vsync. Every camera frame plus the two before it\n"
      "becomes a metric depth frame (sliding window), recorded to DIR/take.mcap (depth,\n"
      "confidence, texture; --record FILE elsewhere; --export-frames also writes depth-N.exr\n"
      "and texture-N.png; --no-write nothing). Prints the statistics each second and a\n"
      "summary (also DIR/summary.json), with the last depth frame's error against the rig's\n"
      "ground truth, and how to open the take. Ctrl-C stops it cleanly.\n"
      "`fringe demo --still` is the single-capture uncalibrated demo.");
  p.bind("output", o.output, "DIR", "output folder");
  p.alias('o', "output");
  p.bind("seconds", o.seconds, "S", "how long the camera runs");
  p.bind("fps", o.fps, "RATE", "camera frame rate");
  bindSize(p, "size", o.width, o.height, "camera resolution (the built-in rig scaled to it)");
  p.bind("scene", o.scene, "SPEC|FILE", "scene (see fringe simulate --help)");
  p.bind("loop", o.loop, "FRAMES",
         "frames rendered ahead and replayed (the scene's motion period)");
  p.bind("calib", o.calib, "FILE", "rig calibration instead of the built-in rig");
  p.bindChoice<decode::AbsoluteMethod>("method", o.method,
                                       {{"tracked", decode::AbsoluteMethod::kTracked},
                                        {"geometric", decode::AbsoluteMethod::kGeometric},
                                        {"marker", decode::AbsoluteMethod::kMarker}},
                                       "three-frame absolute method (default: tracked where a 20 px\n"
                                       "fringe spans 8 camera pixels, else geometric)");
  p.bind("noise", o.photometric.read_noise, "SIGMA", "camera read noise, 8-bit grey levels");
  p.bindChoice<bool>(
      "sync", o.software_sync, {{"locked", false}, {"software", true}},
      "locked: the camera paced by the projector's vsync, each frame one pattern;\n"
      "software: a free-running camera beside the projector, every frame matched to the\n"
      "pattern on screen by its timestamp (mixed and duplicate frames excluded)");
  p.bind("display-hz", o.free_run.display_hz, "HZ",
         "software sync: the virtual projector's refresh rate");
  p.bindScaled("latency-ms", o.free_run.latency_s, 1e-3, "MS",
               "software sync: the virtual rig's display-to-camera latency");
  p.bindWith("camera-phase-ms", "MS",
             "software sync: first exposure start after the first flip (default: the phase that\n"
             "centres each exposure in a pattern, as a lucky free-running camera would be)",
             "", [&o](const std::string& text) {
               char* end = nullptr;
               const double ms = std::strtod(text.c_str(), &end);
               if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(ms))
                 return invalidArgument("--camera-phase-ms must be a number, got '" + text + "'");
               o.camera_phase_s = ms * 1e-3;
               return Status::ok();
             });
  p.bindScaled("flip-jitter-ms", o.free_run.flip_jitter_s, 1e-3, "MS",
               "software sync: scatter of the recorded flip times");
  p.bind("missed-vsync-every", o.free_run.missed_vsync_every, "N",
         "software sync: the projector misses a vsync every N flips (0: never)");
  p.bindFlag("export-frames", o.export_frames,
             "also write every depth frame as DIR/depth-N.exr and texture-N.png (about 2.5 MB a\n"
             "640x480 frame: a disk that falls behind drops frames, counted)");
  addSoftwareSyncOptions(p, o.match, "the rig's --latency-ms");
  addPipelineOptions(p, o.live);
  if (const auto code = parseCommandLine(p, "demo", argc, argv, false)) return *code;
  if (!p.has("sync-latency-ms")) o.match.latency_s = o.free_run.latency_s;
  const std::string& out = o.output;
  // Before the rig renders its frames (seconds at 640x480): every mistyped option at once.
  std::vector<std::string> problems = o.check();
  if (Status s = pipelineOptionsFrom(o.live, out); !s.isOk()) problems.push_back(s.message());
  if (!problems.empty()) return reportFailure("demo", invalidArgument(joinProblems(problems)));
  // The take goes to one MCAP file (compressed: it keeps up with 1080p60 on an ordinary disk);
  // the per-frame EXR export (10 MB a frame at 1280x1024, more than most disks take at 60 fps)
  // only when asked for.
  if (!o.export_frames) options.output_dir.clear();
  if (!o.live.no_write && options.recording.path.empty())
    options.recording.path = (std::filesystem::path(out) / "take.mcap").string();
  if (!options.recording.path.empty()) {
    std::error_code made;
    std::filesystem::create_directories(out, made);
    if (made) return reportFailure("demo", ioError("cannot create " + out + ": " + made.message()));
  }
  decode::RigCalibration rig;
  if (!o.calib.empty()) {
    auto read = io::readCalibration(o.calib);
    if (!read) return reportFailure("demo", read.status());
    rig = *read;
  } else {
    rig = decode::defaultVirtualRig(o.width, o.height);
  }
  auto scene = p.has("scene") ? sceneFrom(p) : capture::parseSceneSpec(o.scene);
  if (!scene) return reportFailure("demo", scene.status());
  const capture::PhotometricOptions& photometric = o.photometric;

  // The working window comes from the scene (as an operator would set it for a subject):
  // its lit depth extent +-30 mm, and the finest geometric period that resolves it.
  Stopwatch prepare;
  capture::VirtualCameraOptions camera_options;
  camera_options.fps = o.fps;
  camera_options.loop_frames = o.loop;
  camera_options.frame_limit = o.frameLimit();
  decode::PatternSetSpec spec;
  spec.method = o.method;
  spec.projector_width = rig.projector.width;
  spec.projector_height = rig.projector.height;
  // A first camera with placeholder patterns gives the truth, hence the window and period.
  double z_min = 0, z_max = 0;
  {
    auto probe_rig = capture::VirtualRig::create(rig, *scene, photometric);
    if (!probe_rig) return reportFailure("demo", probe_rig.status());
    double lo = 1e18, hi = 0;
    for (int f = 0; f < o.loop; f += std::max(1, o.loop / 12)) {
      auto truth = (*probe_rig)->truth(f);
      if (!truth) return reportFailure("demo", truth.status());
      const auto [near, far] = capture::litDepthRange(**truth);
      if (far > 0) {
        lo = std::min(lo, near);
        hi = std::max(hi, far);
      }
    }
    if (hi <= 0)
      return reportFailure("demo",
                           badInput("the projector lights nothing the camera sees in this scene"));
    z_min = lo - 30.0;
    z_max = hi + 30.0;
  }
  if (!p.has("method")) spec.method = pipeline::defaultLiveMethod(rig, spec.orientation, z_min, z_max);
  spec.period = pipeline::livePeriod(rig, spec.method, spec.orientation, z_min, z_max);
  spec.marker_spacing = pipeline::liveMarkerSpacing(rig, spec, z_min, z_max);
  spec.marker_families = pipeline::liveMarkerFamilies(spec);
  auto patterns = decode::generatePatternSet(spec);
  if (!patterns) return reportFailure("demo", patterns.status());
  std::printf(
      "demo: rendering %d frames of the virtual rig (%dx%d, %s patterns, period %g px, %.0f-%.0f "
      "mm)...\n",
      o.loop, rig.camera.width, rig.camera.height, decode::toString(spec.method), spec.period,
      z_min, z_max);
  std::fflush(stdout);
  // Software sync: the projector's flips go onto this timeline as the virtual projector
  // "shows" them; the matcher reads it on the framer thread. It outlives the pipeline.
  sync::FlipTimeline timeline(4096);
  std::shared_ptr<pipeline::TimelineAssigner> assigner;
  std::unique_ptr<capture::FrameSource> source;
  std::function<Result<const capture::GroundTruth*>(uint64_t)> truth_of;
  if (o.software_sync) {
    const capture::FreeRunOptions fr = o.freeRun();
    printExposureAdvice(
        "demo", {fr.display_hz, 1, fr.camera_fps, fr.exposure_s, o.match.timing_sigma_s, true});
    auto made = capture::FreeRunRig::create(
        rig, *scene, photometric, std::move(patterns.value()), fr,
        [&timeline](uint64_t flip, int pattern, MonotonicTime recorded, bool missed_vsync) {
          timeline.publish({flip, pattern, recorded, missed_vsync});
        });
    if (!made) return reportFailure("demo", made.status());
    capture::FreeRunRig* rig_ptr = made->get();
    truth_of = [rig_ptr](uint64_t s) { return rig_ptr->truth(s); };
    auto matcher = sync::FrameMatcher::create(o.match);
    if (!matcher) return reportFailure("demo", matcher.status());
    assigner = std::make_shared<pipeline::TimelineAssigner>(timeline, std::move(matcher.value()));
    source = std::move(made.value());
  } else {
    auto camera = capture::VirtualCamera::create(rig, *scene, photometric,
                                                 std::move(patterns.value()), camera_options);
    if (!camera) return reportFailure("demo", camera.status());
    capture::VirtualCamera* camera_ptr = camera->get();
    truth_of = [camera_ptr](uint64_t s) { return camera_ptr->truth(s); };
    source = std::move(camera.value());
  }

  if (assigner) options.assign_patterns = [assigner](Frame& f) { assigner->assign(f); };
  options.decode.patterns = spec;
  options.decode.z_min = z_min;
  options.decode.z_max = z_max;
  if (!options.recording.path.empty()) {
    auto yaml = calibrationYaml(rig);
    if (!yaml) return reportFailure("demo", yaml.status());
    options.recording.calibration_yaml = *yaml;
    options.recording.configuration_json =
        pipeline::withPipelineSettings(nlohmann::json{{"command", "demo"},
                                                      {"method", decode::toString(spec.method)},
                                                      {"period", spec.period},
                                                      {"marker_spacing", spec.marker_spacing},
                       {"marker_families", spec.marker_families},
                                                      {"marker_families", spec.marker_families},
                                                      {"z_min_mm", z_min},
                                                      {"z_max_mm", z_max},
                                                      {"fps", o.fps},
                                                      {"scene", o.scene}},
                                       options)
            .dump();
  }
  auto pipe = pipeline::Pipeline::create(std::move(source), rig, options);
  if (!pipe) return reportFailure("demo", pipe.status());
  std::printf(
      "demo: %s -> %d decode worker%s -> %s (ready in %.1f s)\n",
      (*pipe)->source().describe().c_str(), options.workers, options.workers == 1 ? "" : "s",
      options.output_dir.empty() ? "no disk output" : out.c_str(), prepare.elapsedMs() / 1000.0);
  std::fflush(stdout);
  auto preview = openPreview(o.live.preview, rig.camera, float(z_min), float(z_max));
  if (!preview) return reportFailure("demo", preview.status());
  decode::SharedDepthFrame last;
  pipeline::RunLoopOptions loop_options;
  loop_options.quiet = o.live.quiet;
  loop_options.last_frame = &last;
  loop_options.preview = preview->get();
  loop_options.record_path = options.recording.path;
  const auto totals = pipeline::runToEnd(**pipe, loop_options);
  if (Status s = saveScreenshot(o.live.preview, preview->get()); !s.isOk())
    return reportFailure("demo", s);
  if (*preview) {
    std::printf(
        "demo: preview drew %llu depth frames, skipped %llu (the pipeline never waited for it)\n",
        static_cast<unsigned long long>((*preview)->stats().drawn),
        static_cast<unsigned long long>((*preview)->stats().skipped));
  }
  preview->reset();

  // The last depth frame against the rig's truth for its camera frame.
  nlohmann::json accuracy;
  if (last) {
    auto truth = truth_of(last->sequence);
    if (truth) {
      const capture::DepthError e = capture::compareWithTruth(last->depth.cview(), **truth);
      accuracy = {{"sequence", last->sequence},
                  {"rmse_mm", e.rmse_mm},
                  {"coverage_of_lit", e.coverageOfLit()},
                  {"outliers_over_5mm", e.outliers}};
      std::printf(
          "demo: last depth frame (camera frame %llu) against the truth: RMSE %.3f mm, %.1f%% of "
          "lit pixels, %llu outliers\n",
          static_cast<unsigned long long>(last->sequence), e.rmse_mm, 100.0 * e.coverageOfLit(),
          static_cast<unsigned long long>(e.outliers));
    }
  }
  last.reset();
  pipeline::printSummary("demo", totals, out);
  nlohmann::json summary = pipeline::summaryJson(totals);
  if (assigner) pipeline::printSyncSummary("demo", assigner->stats(), summary);
  summary["command"] = "demo";
  summary["source"] = {
      {"kind", o.software_sync ? "virtual rig, free-running camera" : "virtual rig"},
      {"width", rig.camera.width},
      {"height", rig.camera.height},
      {"fps", o.fps},
      {"loop_frames", o.loop}};
  summary["decode"] = {{"method", decode::toString(spec.method)},
                       {"period", spec.period},
                       {"marker_spacing", spec.marker_spacing},
                       {"z_min_mm", z_min},
                       {"z_max_mm", z_max},
                       {"workers", options.workers}};
  if (!accuracy.is_null()) summary["last_frame_accuracy"] = accuracy;
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  const Status written = io::writeFileAtomically(
      (std::filesystem::path(out) / "summary.json").string(), summary.dump(2) + "\n");
  if (!written.isOk()) return reportFailure("demo", written);
  if (!options.recording.path.empty() && totals.recorder.recorded > 0) {
    const std::string& take = options.recording.path;
    std::printf(
        "demo: watch the take: fringe view %s\n"
        "demo: depth frames as EXR, PNG or PLY files: fringe export %s -o frames/\n"
        "demo: what it holds: fringe info %s\n",
        take.c_str(), take.c_str(), take.c_str());
  }
  return pipeline::exitCodeFor(totals);
}

}  // namespace fringe::tools
