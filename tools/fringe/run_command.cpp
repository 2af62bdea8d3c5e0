// `fringe run`: recorded fringe frames (images, a video, a recording's raw frames) or a live
// camera through the real-time pipeline; with --sync software|usb Fringe drives the projector.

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

enum class SyncMode { kCount, kSoftware, kUsb };

// `fringe run`'s options, bound to these fields: the pipeline's (live_options.h), the decode
// settings in live.pipeline.decode (their command-line bounds are checked here), the
// camera's, the projector's and the sync's.
struct RunOptions {
  LiveOptions live;
  std::string source;  // images:DIR, video:FILE or recording:FILE; empty: --camera
  std::string output;
  std::string calib;                       // empty: a recording's own
  capture::ImageSequenceOptions sequence;  // the camera rate and offset
  double seconds = 0;                      // a live camera: stop after this long; 0: Ctrl-C
  SyncMode sync = SyncMode::kCount;
  render::ProjectorOptions projector;  // --sync software|usb: Fringe drives it
  sync::MatchOptions match = defaultMatchOptions();
  sync::UsbLinkOptions usb;
  TriggerOptions trigger;
  CameraOptions camera;

  bool timelineSync() const { return sync != SyncMode::kCount; }
  const char* syncName() const { return sync == SyncMode::kUsb ? "usb" : "software"; }
  // The ranges of what this run uses (the projector's and the sync's only with --sync
  // software|usb, the camera's only with --camera), every problem at once.
  std::vector<std::string> check() const;
};

std::vector<std::string> RunOptions::check() const {
  std::vector<std::string> problems = sequence.check();
  auto add = [&problems](std::vector<std::string> more) {
    for (auto& problem : more) problems.push_back(std::move(problem));
  };
  checkRange(problems, "period", live.pipeline.decode.patterns.period, 3.0, 65536.0);
  checkRange(problems, "z-min", live.pipeline.decode.z_min, 1e-3, 1e7);
  checkRange(problems, "z-max", live.pipeline.decode.z_max, 1e-3, 1e7);
  checkRange(problems, "seconds", seconds, 0.0, 1e9);
  if (!camera.camera.empty()) add(camera.check());
  if (timelineSync()) {
    add(projector.check());
    add(match.check());
  }
  if (sync == SyncMode::kUsb) {
    add(usb.check());
    add(trigger.check());
  }
  return problems;
}

}  // namespace

int runRun(int argc, char** argv) {
  RunOptions o;
  pipeline::PipelineOptions& options = o.live.pipeline;
  // Unset (no --method, none recorded): pipeline::defaultLiveMethod for the rig and window.
  options.decode.patterns.method = pipeline::kDefaultLiveMethod;
  ArgParser p(
      "run",
      "--source images:DIR|video:FILE|recording:FILE | --camera v4l2:PATH  --calib FILE -o DIR "
      "[options]",
      "Decodes a fringe sequence through the real-time pipeline: every frame plus the two\n"
      "before it becomes a metric depth frame. Recorded sources run offline (nothing is\n"
      "dropped: the pipeline waits for the disk); a live camera runs at its own rate until\n"
      "--seconds or Ctrl-C, and frames the pipeline has no room for are dropped and counted.\n"
      "The frames show the three-frame set of --method, cycling; --frames-per-pattern and\n"
      "--first-phase are the seed decode app's camera rate and offset (for a camera: its\n"
      "driver's sequence numbers). Writes DIR/depth-N.exr, texture-N.png and summary.json.");
  p.bind("source", o.source, "images:DIR|video:FILE|recording:FILE",
         "the frames: a folder of images, a video, or a Fringe recording made with --record-raw\n"
         "(its calibration and settings are the defaults)");
  p.bind("output", o.output, "DIR", "output folder");
  p.alias('o', "output");
  p.bind("calib", o.calib, "FILE", "rig calibration (OpenCV YAML)");
  p.bindChoice<decode::AbsoluteMethod>("method", options.decode.patterns.method,
                                       {{"tracked", decode::AbsoluteMethod::kTracked},
                                        {"geometric", decode::AbsoluteMethod::kGeometric},
                                        {"marker", decode::AbsoluteMethod::kMarker}},
                                       "the three-frame set the frames show (default: what `fringe\n"
                                       "patterns --live` writes for this calibration and window)");
  p.bind("period", options.decode.patterns.period, "PIXELS", "fringe period of the set, projector pixels",
         "the live period for the method, calibration and window");
  p.bind("marker-spacing", options.decode.patterns.marker_spacing, "FRINGES",
         "tracked and marker sets: fringes from one marker stripe to the next, 0 for one stripe\n"
         "in the middle",
         "what `fringe patterns --live` writes for this calibration and window, or the recording's");
  p.bind("marker-families", options.decode.patterns.marker_families, "N",
         "tracked and marker sets: stripe families, each in its own bands of 32 projector rows\n"
         "and S / N fringes after the one before (1..4)",
         "what `fringe patterns --live` writes for the spacing, or the recording's");
  p.bind("z-min", options.decode.z_min, "MM",
         "nearest depth (and the geometric method's reference)");
  p.bind("z-max", options.decode.z_max, "MM", "farthest depth");
  p.bind("frames-per-pattern", o.sequence.frames_per_pattern, "N",
         "camera frames per projected pattern");
  p.bind("first-phase", o.sequence.first_phase_frame, "K",
         "file frame index where the cycle's first pattern starts");
  p.bind("seconds", o.seconds, "S", "a live camera: stop after S seconds (0: until Ctrl-C)");
  p.bindChoice<SyncMode>(
      "sync", o.sync,
      {{"count", SyncMode::kCount}, {"software", SyncMode::kSoftware}, {"usb", SyncMode::kUsb}},
      "a live camera: how each frame's pattern is known. count: the driver's sequence\n"
      "numbers (--frames-per-pattern, --first-phase; a camera locked to the projector);\n"
      "software: Fringe drives the projector (--projector-monitor) and matches each frame\n"
      "to the pattern on screen by its timestamp (--sync-latency-ms from fringe calibrate\n"
      "latency); usb: the same, with the flips timed by a USB sync controller's VSYNC\n"
      "input, which can also trigger the camera (--trigger-*); its --sync-latency-ms\n"
      "counts from the VSYNC edge (a triggered camera: the trigger delay plus the\n"
      "camera's own trigger-to-exposure delay)");
  p.bind("projector-monitor", o.projector.monitor, "N",
         "--sync software|usb: the projector's monitor");
  p.bindFlag("projector-windowed", o.projector.fullscreen,
             "--sync software|usb: a projector window, not fullscreen", false);
  p.bind("hold", o.projector.hold, "N", "--sync software|usb: vsyncs each pattern is shown");
  p.bind("sync-patch", o.projector.sync_patch, "PX",
         "--sync usb: a toggling square of this side in the projector's top-left corner, for a\n"
         "photodiode on the controller's input (HDMI projectors; with --sync-both-edges; 0: none)");
  addSoftwareSyncOptions(p, o.match, "");  // required with --sync software|usb
  addSyncUsbOptions(p, o.usb);
  addTriggerOptions(p, o.trigger);
  addCameraOptions(p, o.camera);
  addPipelineOptions(p, o.live);
  if (const auto code = parseCommandLine(p, "run", argc, argv, false)) return *code;
  if (o.timelineSync() && o.camera.camera.empty()) {
    return reportFailure("run", invalidArgument(std::string("--sync ") + o.syncName() +
                                                " needs a live --camera (recorded frames have no "
                                                "projector running beside them)"));
  }
  if (o.timelineSync() && !p.has("sync-latency-ms")) {
    return reportFailure("run", invalidArgument(std::string("--sync ") + o.syncName() +
                                                " needs --sync-latency-ms: measure it with "
                                                "`fringe calibrate latency --camera ...`"));
  }
  if (Status s = applyCameraConfig(p); !s.isOk()) return reportFailure("run", s);
  const bool from_camera = !o.camera.camera.empty();
  if (o.source.empty() && !from_camera)
    return reportFailure(
        "run", invalidArgument(
                   "missing --source images:DIR|video:FILE|recording:FILE or --camera v4l2:PATH"));
  if (!o.source.empty() && from_camera)
    return reportFailure("run", invalidArgument("give --source or --camera, not both"));
  if (o.output.empty()) return reportFailure("run", invalidArgument("missing -o DIR"));
  std::string path;
  const bool from_recording = o.source.rfind("recording:", 0) == 0;
  if (from_camera)
    path = o.camera.camera;
  else if (o.source.rfind("images:", 0) == 0)
    path = o.source.substr(7);
  else if (o.source.rfind("video:", 0) == 0)
    path = o.source.substr(6);
  else if (from_recording)
    path = o.source.substr(10);
  else
    return reportFailure(
        "run", invalidArgument("--source must be images:DIR, video:FILE or recording:FILE"));
  // A recording brings its own calibration and the settings it was decoded with live; the
  // command line overrides them.
  std::unique_ptr<capture::RecordingSource> recording;
  nlohmann::json recorded_settings = nlohmann::json::object();
  if (from_recording) {
    auto opened = capture::RecordingSource::open(path);
    if (!opened) return reportFailure("run", opened.status());
    recording = std::move(opened.value());
    for (const auto& [name, data] : recording->contents().attachments) {
      if (name != "configuration.json") continue;
      recorded_settings = nlohmann::json::parse(data, nullptr, false);
      if (!recorded_settings.is_object()) recorded_settings = nlohmann::json::object();
    }
  }
  if (o.calib.empty() && !recording)
    return reportFailure(
        "run", invalidArgument("missing --calib FILE (metric decoding needs the rig calibration)"));
  auto rig = !o.calib.empty() ? io::readCalibration(o.calib)
                              : io::recordingCalibration(recording->contents());
  if (!rig) return reportFailure("run", rig.status());
  // Through the parser, as if typed: a recorded value is parsed and checked like a typed one.
  for (const auto& [option, key] :
       {std::pair{"method", "method"}, std::pair{"period", "period"}, std::pair{"marker-spacing", "marker_spacing"},
        std::pair{"marker-families", "marker_families"},
        std::pair{"z-min", "z_min_mm"}, std::pair{"z-max", "z_max_mm"}}) {
    if (p.has(option) || !recorded_settings.contains(key)) continue;
    const auto& v = recorded_settings[key];
    if (Status s = p.set(option, v.is_string() ? v.get<std::string>() : v.dump()); !s.isOk())
      return reportFailure("run", badInput(path + ": its recorded settings: " + s.message()));
  }
  options.decode.patterns.projector_width = rig->projector.width;
  options.decode.patterns.projector_height = rig->projector.height;
  if (!p.has("method")) {
    options.decode.patterns.method = pipeline::defaultLiveMethod(
        *rig, options.decode.patterns.orientation, options.decode.z_min, options.decode.z_max);
    // The live default's cycle is pre-compensated for a measured response (patterns --live).
    if (options.decode.patterns.precompensation.isLinear())
      options.decode.patterns.precompensation = pipeline::livePrecompensation(*rig);
  }
  if (!p.has("period"))
    options.decode.patterns.period =
        pipeline::livePeriod(*rig, options.decode.patterns.method, options.decode.patterns.orientation,
                             options.decode.z_min, options.decode.z_max);
  // A recording made before sets had several stripes carries none: one stripe.
  const bool recorded_one_stripe = recorded_settings.contains("method") && !recorded_settings.contains("marker_spacing");
  if (!p.has("marker-spacing") && !recorded_settings.contains("marker_spacing")) {
    options.decode.patterns.marker_spacing =
        recorded_one_stripe ? 0
                            : pipeline::liveMarkerSpacing(*rig, options.decode.patterns, options.decode.z_min,
                                                          options.decode.z_max);
  }
  // A recording made before sets had stripe families carries none: one family.
  const bool recorded_one_family = recorded_settings.contains("method") && !recorded_settings.contains("marker_families");
  if (!p.has("marker-families") && !recorded_settings.contains("marker_families"))
    options.decode.patterns.marker_families =
        recorded_one_family ? 1 : pipeline::liveMarkerFamilies(options.decode.patterns);
  // Every range at once, before a camera, a projector or a controller opens.
  std::vector<std::string> problems = o.check();
  if (Status s = pipelineOptionsFrom(o.live, o.output); !s.isOk()) problems.push_back(s.message());
  if (!problems.empty()) return reportFailure("run", invalidArgument(joinProblems(problems)));
  std::unique_ptr<capture::FrameSource> source;
  if (recording) {
    source = std::move(recording);
  } else if (from_camera) {
    auto opened = openCamera(o.camera, o.sequence.frames_per_pattern, o.sequence.first_phase_frame);
    if (!opened) return reportFailure("run", opened.status());
    if (opened.value()->format().width != rig->camera.width ||
        opened.value()->format().height != rig->camera.height)
      return reportFailure(
          "run",
          invalidArgument("the camera delivers " + std::to_string(opened.value()->format().width) +
                          "x" + std::to_string(opened.value()->format().height) +
                          " but the calibration is for " + std::to_string(rig->camera.width) + "x" +
                          std::to_string(rig->camera.height) + " (set --camera-size)"));
    source = std::move(opened.value());
  } else {
    auto opened = capture::ImageSequenceSource::open(path, o.sequence);
    if (!opened) return reportFailure("run", opened.status());
    source = std::move(opened.value());
  }
  if (!options.recording.path.empty()) {
    auto yaml = calibrationYaml(*rig);
    if (!yaml) return reportFailure("run", yaml.status());
    options.recording.calibration_yaml = *yaml;
    options.recording.configuration_json =
        pipeline::withPipelineSettings(
            nlohmann::json{{"command", "run"},
                           {"source", !o.source.empty() ? o.source : path},
                           {"method", decode::toString(options.decode.patterns.method)},
                           {"period", options.decode.patterns.period},
                           {"marker_spacing", options.decode.patterns.marker_spacing},
                           {"marker_families", options.decode.patterns.marker_families},
                           {"z_min_mm", options.decode.z_min},
                           {"z_max_mm", options.decode.z_max}},
            options)
            .dump();
  }
  const std::string described = source->describe();
  // --sync software|usb: Fringe drives the projector itself, publishing its flips; frames are
  // matched against them (or against the controller's VSYNC edges, paired with them).
  sync::FlipTimeline software_flips(4096), hardware_flips(4096);
  std::unique_ptr<render::ProjectorWindow> projector;
  std::optional<sync::PatternSequence> sequence;
  uint64_t projector_frame = 0;
  std::shared_ptr<pipeline::TimelineAssigner> assigner;
  std::optional<Result<std::unique_ptr<sync::UsbSyncLink>>> link;
  std::unique_ptr<sync::HardwareFlipPump> fuser;  // declared after the link: stops first
  if (o.timelineSync()) {
    const int hold = o.projector.hold;
    auto made_sequence = sync::PatternSequence::create(3, hold);
    if (!made_sequence) return reportFailure("run", made_sequence.status());
    sequence = *made_sequence;
    auto set = decode::generatePatternSet(options.decode.patterns);
    if (!set) return reportFailure("run", set.status());
    std::vector<Image<uint8_t>> screens = decode::quantizePatterns(*set);
    render::ProjectorOptions po = o.projector;
    po.timeline = &software_flips;
    auto window = render::ProjectorWindow::open(screens, po);
    if (!window) return reportFailure("run", window.status());
    projector = std::move(window.value());
    const double refresh = 60.0;  // refined by the window's own measurement as it runs
    printExposureAdvice("run",
                        {refresh, hold,
                         source->format().frames_per_second > 0 ? source->format().frames_per_second
                                                                : refresh / hold,
                         o.match.exposure_s, o.match.timing_sigma_s, o.sync != SyncMode::kUsb});
    const sync::FlipTimeline* matched = &software_flips;
    if (o.sync == SyncMode::kUsb) {
      link.emplace(sync::UsbSyncLink::open(o.usb));
      if (!*link) return reportFailure("run", link->status());
      if (Status st = (**link)->configure(o.trigger.config); !st) return reportFailure("run", st);
      if (Status st = (**link)->start(); !st) return reportFailure("run", st);
      fuser = std::make_unique<sync::HardwareFlipPump>(***link, software_flips, hardware_flips,
                                                       1.0 / refresh);
      matched = &hardware_flips;
    }
    auto matcher = sync::FrameMatcher::create(o.match);
    if (!matcher) return reportFailure("run", matcher.status());
    assigner = std::make_shared<pipeline::TimelineAssigner>(*matched, std::move(matcher.value()));
    options.assign_patterns = [assigner](Frame& f) { assigner->assign(f); };
  }
  auto pipe = pipeline::Pipeline::create(std::move(source), *rig, options);
  if (!pipe) return reportFailure("run", pipe.status());
  std::printf("run: %s -> %s\n", described.c_str(),
              options.output_dir.empty() ? "no disk output" : o.output.c_str());
  std::fflush(stdout);  // a log that follows the run sees it start
  auto preview = openPreview(o.live.preview, rig->camera, float(options.decode.z_min),
                             float(options.decode.z_max));
  if (!preview) return reportFailure("run", preview.status());
  std::function<bool(std::string&)> tick;
  if (projector) {
    tick = [&](std::string& why) {
      auto flipped = projector->present(sequence->patternAt(projector_frame++));
      if (!flipped) {
        why = "projector: " + flipped.status().message();
        return false;
      }
      if (projector->closeRequested()) {
        why = "projector window closed";
        return false;
      }
      return true;
    };
  }
  pipeline::RunLoopOptions loop_options;
  loop_options.quiet = o.live.quiet;
  loop_options.seconds_limit = o.seconds;
  loop_options.preview = preview->get();
  loop_options.record_path = options.recording.path;
  loop_options.tick = tick;
  const auto totals = pipeline::runToEnd(**pipe, loop_options);
  if (fuser) fuser->stop();
  if (Status s = saveScreenshot(o.live.preview, preview->get()); !s.isOk())
    return reportFailure("run", s);
  preview->reset();
  pipeline::printSummary("run", totals, o.output);
  if (!totals.source_error.empty())
    std::fprintf(stderr, "fringe run: %s\n", totals.source_error.c_str());
  nlohmann::json summary = pipeline::summaryJson(totals);
  if (assigner) pipeline::printSyncSummary("run", assigner->stats(), summary);
  if (projector) {
    const auto& ps = projector->stats();
    std::printf("run: projector: %llu flips at %.2f Hz, %llu missed vsyncs\n",
                static_cast<unsigned long long>(ps.flips), ps.refresh_hz,
                static_cast<unsigned long long>(ps.missed_vsyncs));
    summary["projector"] = {{"flips", ps.flips}, {"missed_vsyncs", ps.missed_vsyncs}};
  }
  if (fuser) {
    const auto fs = fuser->stats();
    const auto lc = link && *link ? (**link)->counters() : sync::UsbLinkCounters{};
    std::printf(
        "run: sync controller: %llu VSYNC edges, %llu paired with the projector's flips, "
        "%llu the projector missed; %llu lost on the controller, %llu disconnects, %.2f s "
        "without sync\n",
        static_cast<unsigned long long>(fs.edges), static_cast<unsigned long long>(fs.paired),
        static_cast<unsigned long long>(fs.held),
        static_cast<unsigned long long>(lc.lost_on_device),
        static_cast<unsigned long long>(lc.disconnects), lc.sync_lost_s);
    summary["sync_controller"] = {{"edges", fs.edges},
                                  {"paired", fs.paired},
                                  {"held", fs.held},
                                  {"lost_on_device", lc.lost_on_device},
                                  {"disconnects", lc.disconnects},
                                  {"sync_lost_s", lc.sync_lost_s}};
  }
  summary["command"] = "run";
  summary["source"] = !o.source.empty() ? o.source : path;
  if (const auto counters = (*pipe)->source().counters(); !counters.empty()) {
    nlohmann::json camera = nlohmann::json::object();
    for (const auto& [name, value] : counters) camera[name] = value;
    summary["camera"] = camera;
    std::printf("run: camera %s\n", camera.dump().c_str());
  }
  std::error_code ec;
  std::filesystem::create_directories(o.output, ec);
  const Status written = io::writeFileAtomically(
      (std::filesystem::path(o.output) / "summary.json").string(), summary.dump(2) + "\n");
  if (!written.isOk()) return reportFailure("run", written);
  return pipeline::exitCodeFor(totals);
}

}  // namespace fringe::tools
