// `fringe demo`: the virtual rig as a live 60 fps camera through the real-time pipeline,
// recorded to one MCAP take; `fringe demo --still`: one synthetic capture decoded with the
// uncalibrated decoder and compared with the truth.

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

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
#include "preview_options.h"
#include "sync_options.h"

namespace fringe::tools {

int runStillDemo(int argc, char** argv) {
  ArgParser p(
      "demo --still", "[-o DIR] [options]",
      "Renders three fringe images of a synthetic scene (a sphere on a plane, sensor noise\n"
      "included), writes them to DIR/capture/, decodes them into DIR/ exactly as `fringe\n"
      "decode` would, and compares the unwrapped phase with the scene's true phase.");
  p.option("output", "DIR", "output folder", "fringe-demo-still");
  p.alias('o', "output");
  p.option("scene", "NAME", "plane, sphere, steps or two-objects", "sphere");
  p.option("size", "WxH", "camera resolution", "640x480");
  p.option("noise", "SIGMA", "sensor noise, grey levels", "1");
  p.option("unwrap", "quality|fast", "spatial unwrapping mode", "quality");
  if (const auto code = parseCommandLine(p, "demo --still", argc, argv, false)) return *code;
  Status status;
  capture::SyntheticOptions scene;
  auto shape = capture::parseSyntheticShape(p.get("scene").value_or("sphere"));
  if (!shape) return reportFailure("demo", shape.status());
  scene.shape = *shape;
  auto size = parseSize(p.get("size").value_or("640x480"));
  if (!size) return reportFailure("demo", size.status());
  scene.width = size->first;
  scene.height = size->second;
  auto noise = p.getDouble("noise", 1.0, 0.0, 100.0);
  if (!noise) return reportFailure("demo", noise.status());
  scene.noise_sigma = *noise;
  auto mode = p.getChoice("unwrap", "quality", {"quality", "fast"});
  if (!mode) return reportFailure("demo", mode.status());
  const auto problems = scene.check();
  if (!problems.empty()) return reportFailure("demo", invalidArgument(joinProblems(problems)));

  auto capture = capture::renderSyntheticFringes(scene);
  if (!capture) return reportFailure("demo", capture.status());
  const std::string out = p.get("output").value_or("fringe-demo-still");
  const std::string capture_dir = (std::filesystem::path(out) / "capture").string();
  status = io::prepareOutputDirectory(capture_dir);
  if (!status.isOk()) return reportFailure("demo", status);

  DecodeJob job;
  job.output_dir = out;
  job.options.unwrap.mode =
      *mode == "quality" ? decode::UnwrapMode::kQuality : decode::UnwrapMode::kFast;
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
  pipeline::PipelineOptions options;  // the pipeline options below are bound to its fields
  ArgParser p(
      "demo", "[-o DIR] [options]",
      "The virtual projector-camera rig as a live camera: a head turning and nodding before a\n"
      "wall, the projector cycling the three geometric-method patterns one per frame, the\n"
      "camera at --fps paced by a virtual vsync. Every camera frame plus the two before it\n"
      "becomes a metric depth frame (sliding window), recorded to DIR/take.mcap (depth,\n"
      "confidence, texture; --record FILE elsewhere; --export-frames also writes depth-N.exr\n"
      "and texture-N.png; --no-write nothing). Prints the statistics each second and a\n"
      "summary (also DIR/summary.json), with the last depth frame's error against the rig's\n"
      "ground truth, and how to open the take. Ctrl-C stops it cleanly.\n"
      "`fringe demo --still` is the single-capture uncalibrated demo.");
  p.option("output", "DIR", "output folder", "fringe-demo");
  p.alias('o', "output");
  p.option("seconds", "S", "how long the camera runs", "3");
  p.option("fps", "RATE", "camera frame rate", "60");
  p.option("size", "WxH", "camera resolution (the built-in rig scaled to it)", "640x480");
  p.option("scene", "SPEC|FILE", "scene (see fringe simulate --help)", kDefaultLiveScene);
  p.option("loop", "FRAMES", "frames rendered ahead and replayed (the scene's motion period)",
           "60");
  p.option("calib", "FILE", "rig calibration instead of the built-in rig");
  p.option("method", "geometric|marker", "three-frame absolute method", "geometric");
  p.option("noise", "SIGMA", "camera read noise, 8-bit grey levels", "1");
  p.option("sync", "locked|software",
           "locked: the camera paced by the projector's vsync, each frame one pattern;\n"
           "software: a free-running camera beside the projector, every frame matched to the\n"
           "pattern on screen by its timestamp (mixed and duplicate frames excluded)",
           "locked");
  p.option("display-hz", "HZ", "software sync: the virtual projector's refresh rate", "60");
  p.option("latency-ms", "MS", "software sync: the virtual rig's display-to-camera latency", "30");
  p.option("camera-phase-ms", "MS",
           "software sync: first exposure start after the first flip (default: the phase that\n"
           "centres each exposure in a pattern, as a lucky free-running camera would be)");
  p.option("flip-jitter-ms", "MS", "software sync: scatter of the recorded flip times", "0.2");
  p.option("missed-vsync-every", "N", "software sync: the projector misses a vsync every N flips",
           "0 (never)");
  p.flag("export-frames",
         "also write every depth frame as DIR/depth-N.exr and texture-N.png (about 2.5 MB a\n"
         "640x480 frame: a disk that falls behind drops frames, counted)");
  addSoftwareSyncOptions(p);
  addPipelineOptions(p, options);
  if (const auto code = parseCommandLine(p, "demo", argc, argv, false)) return *code;
  auto sync_mode = p.getChoice("sync", "locked", {"locked", "software"});
  if (!sync_mode) return reportFailure("demo", sync_mode.status());
  const bool software_sync = *sync_mode == "software";
  const std::string out = p.get("output").value_or("fringe-demo");
  auto seconds = p.getDouble("seconds", 3.0, 0.05, 86400.0);
  auto fps = p.getDouble("fps", 60.0, 1.0, 1000.0);
  auto loop = p.getInt("loop", 60, 3, 10000);
  auto noise = p.getDouble("noise", 1.0, 0.0, 100.0);
  auto method = p.getChoice("method", "geometric", {"geometric", "marker"});
  for (const Status* s :
       {&seconds.status(), &fps.status(), &loop.status(), &noise.status(), &method.status()}) {
    if (!s->isOk()) return reportFailure("demo", *s);
  }
  // Before the rig renders its frames (seconds at 640x480): a mistyped option fails at once.
  if (Status s = pipelineOptionsFrom(p, options, out); !s.isOk()) return reportFailure("demo", s);
  // The take goes to one MCAP file (compressed: it keeps up with 1080p60 on an ordinary disk);
  // the per-frame EXR export (10 MB a frame at 1280x1024, more than most disks take at 60 fps)
  // only when asked for.
  if (!p.has("export-frames")) options.output_dir.clear();
  if (!p.has("no-write") && options.recording.path.empty())
    options.recording.path = (std::filesystem::path(out) / "take.mcap").string();
  if (!options.recording.path.empty()) {
    std::error_code made;
    std::filesystem::create_directories(out, made);
    if (made) return reportFailure("demo", ioError("cannot create " + out + ": " + made.message()));
  }
  decode::RigCalibration rig;
  if (p.has("calib")) {
    auto read = io::readCalibration(*p.get("calib"));
    if (!read) return reportFailure("demo", read.status());
    rig = *read;
  } else {
    auto size = parseSize(p.get("size").value_or("640x480"));
    if (!size) return reportFailure("demo", size.status());
    rig = decode::defaultVirtualRig(size->first, size->second);
  }
  auto scene = p.has("scene") ? sceneFrom(p) : capture::parseSceneSpec(kDefaultLiveScene);
  if (!scene) return reportFailure("demo", scene.status());
  capture::PhotometricOptions photometric;
  photometric.read_noise = *noise;
  photometric.exposure = 0.6;

  // The working window comes from the scene (as an operator would set it for a subject):
  // its lit depth extent +-30 mm, and the finest geometric period that resolves it.
  Stopwatch prepare;
  capture::VirtualCameraOptions camera_options;
  camera_options.fps = *fps;
  camera_options.loop_frames = *loop;
  camera_options.frame_limit = uint64_t(std::llround(*seconds * *fps));
  decode::PatternSetSpec spec;
  spec.method =
      *method == "marker" ? decode::AbsoluteMethod::kMarker : decode::AbsoluteMethod::kGeometric;
  spec.projector_width = rig.projector.width;
  spec.projector_height = rig.projector.height;
  // A first camera with placeholder patterns gives the truth, hence the window and period.
  double z_min = 0, z_max = 0;
  {
    auto probe_rig = capture::VirtualRig::create(rig, *scene, photometric);
    if (!probe_rig) return reportFailure("demo", probe_rig.status());
    double lo = 1e18, hi = 0;
    for (int f = 0; f < *loop; f += std::max(1, *loop / 12)) {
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
  spec.period =
      spec.method == decode::AbsoluteMethod::kGeometric
          ? std::ceil(1.05 * decode::geometricPeriodFor(rig, spec.orientation, z_min, z_max))
          : 20.0;
  auto patterns = decode::generatePatternSet(spec);
  if (!patterns) return reportFailure("demo", patterns.status());
  std::printf(
      "demo: rendering %d frames of the virtual rig (%dx%d, %s patterns, period %g px, %.0f-%.0f "
      "mm)...\n",
      *loop, rig.camera.width, rig.camera.height, decode::toString(spec.method), spec.period, z_min,
      z_max);
  std::fflush(stdout);
  // Software sync: the projector's flips go onto this timeline as the virtual projector
  // "shows" them; the matcher reads it on the framer thread. It outlives the pipeline.
  sync::FlipTimeline timeline(4096);
  std::shared_ptr<pipeline::TimelineAssigner> assigner;
  std::unique_ptr<capture::FrameSource> source;
  std::function<Result<const capture::GroundTruth*>(uint64_t)> truth_of;
  if (software_sync) {
    capture::FreeRunOptions fr;
    auto display = p.getDouble("display-hz", 60.0, 1.0, 1000.0);
    auto latency = p.getDouble("latency-ms", 30.0, 0.0, 1000.0);
    // Centred: (exposure start - latency) half the spare time after a flip.
    auto exposure_ms = p.getDouble("exposure-ms", 4.0, 0.01, 1000.0);
    const double period_ms = 1000.0 / (display ? *display : 60.0);
    const double centred = std::fmod(
        (period_ms - (exposure_ms ? *exposure_ms : 4.0)) / 2 + (latency ? *latency : 30.0),
        period_ms);
    auto phase = p.getDouble("camera-phase-ms", centred, 0.0, 1000.0);
    auto jitter = p.getDouble("flip-jitter-ms", 0.2, 0.0, 10.0);
    auto missed = p.getInt("missed-vsync-every", 0, 0, 1 << 30);
    for (const Status* st : {&display.status(), &latency.status(), &phase.status(),
                             &jitter.status(), &missed.status()}) {
      if (!st->isOk()) return reportFailure("demo", *st);
    }
    auto match = matchOptionsFrom(p, *latency);
    if (!match) return reportFailure("demo", match.status());
    fr.display_hz = *display;
    fr.camera_fps = *fps;
    fr.exposure_s = match->exposure_s;
    fr.latency_s = *latency * 1e-3;
    fr.camera_phase_s = *phase * 1e-3;
    fr.flip_jitter_s = *jitter * 1e-3;
    fr.missed_vsync_every = *missed;
    fr.loop_frames = *loop;
    fr.frame_limit = camera_options.frame_limit;
    printExposureAdvice(
        "demo", {fr.display_hz, 1, fr.camera_fps, fr.exposure_s, match->timing_sigma_s, true});
    auto made = capture::FreeRunRig::create(
        rig, *scene, photometric, std::move(patterns.value()), fr,
        [&timeline](uint64_t flip, int pattern, MonotonicTime recorded, bool missed_vsync) {
          timeline.publish({flip, pattern, recorded, missed_vsync});
        });
    if (!made) return reportFailure("demo", made.status());
    capture::FreeRunRig* rig_ptr = made->get();
    truth_of = [rig_ptr](uint64_t s) { return rig_ptr->truth(s); };
    auto matcher = sync::FrameMatcher::create(*match);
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
        pipeline::withPipelineSettings(
            nlohmann::json{{"command", "demo"},
                           {"method", decode::toString(spec.method)},
                           {"period", spec.period},
                           {"z_min_mm", z_min},
                           {"z_max_mm", z_max},
                           {"fps", *fps},
                           {"scene", p.get("scene").value_or(kDefaultLiveScene)}},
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
  auto preview = openPreview(p, rig.camera, float(z_min), float(z_max));
  if (!preview) return reportFailure("demo", preview.status());
  decode::SharedDepthFrame last;
  pipeline::RunLoopOptions loop_options;
  loop_options.quiet = p.has("quiet");
  loop_options.last_frame = &last;
  loop_options.preview = preview->get();
  loop_options.record_path = options.recording.path;
  const auto totals = pipeline::runToEnd(**pipe, loop_options);
  if (Status s = saveScreenshot(p, preview->get()); !s.isOk()) return reportFailure("demo", s);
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
  summary["source"] = {{"kind", software_sync ? "virtual rig, free-running camera" : "virtual rig"},
                       {"width", rig.camera.width},
                       {"height", rig.camera.height},
                       {"fps", *fps},
                       {"loop_frames", *loop}};
  summary["decode"] = {{"method", decode::toString(spec.method)},
                       {"period", spec.period},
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
