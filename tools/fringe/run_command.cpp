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
#include "preview_options.h"
#include "sync_options.h"

namespace fringe::tools {

int runRun(int argc, char** argv) {
  pipeline::PipelineOptions options;  // the pipeline options below are bound to its fields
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
  p.option("source", "images:DIR|video:FILE|recording:FILE",
           "the frames: a folder of images, a video, or a Fringe recording made with --record-raw\n"
           "(its calibration and settings are the defaults)");
  p.option("output", "DIR", "output folder");
  p.alias('o', "output");
  p.option("calib", "FILE", "rig calibration (OpenCV YAML)");
  p.option("method", "geometric|marker", "the three-frame set the frames show", "geometric");
  p.option("period", "PIXELS", "fringe period of the set, projector pixels", "20");
  p.option("z-min", "MM", "nearest depth (and the geometric method's reference)", "400");
  p.option("z-max", "MM", "farthest depth", "2000");
  p.option("frames-per-pattern", "N", "camera frames per projected pattern", "1");
  p.option("first-phase", "K", "file frame index where the cycle's first pattern starts", "0");
  p.option("seconds", "S", "a live camera: stop after S seconds (0: until Ctrl-C)", "0");
  p.option("sync", "count|software|usb",
           "a live camera: how each frame's pattern is known. count: the driver's sequence\n"
           "numbers (--frames-per-pattern, --first-phase; a camera locked to the projector);\n"
           "software: Fringe drives the projector (--projector-monitor) and matches each frame\n"
           "to the pattern on screen by its timestamp (--sync-latency-ms from fringe calibrate\n"
           "latency); usb: the same, with the flips timed by a USB sync controller's VSYNC\n"
           "input, which can also trigger the camera (--trigger-*); its --sync-latency-ms\n"
           "counts from the VSYNC edge (a triggered camera: the trigger delay plus the\n"
           "camera's own trigger-to-exposure delay)",
           "count");
  p.option("projector-monitor", "N", "--sync software|usb: the projector's monitor", "0");
  p.flag("projector-windowed", "--sync software|usb: a projector window, not fullscreen");
  p.option("hold", "N", "--sync software|usb: vsyncs each pattern is shown", "1");
  p.option("sync-patch", "PX",
           "--sync usb: a toggling square of this side in the projector's top-left corner, for a\n"
           "photodiode on the controller's input (HDMI projectors; with --sync-both-edges)",
           "0 (none)");
  addSoftwareSyncOptions(p);
  addSyncUsbOptions(p);
  addTriggerOptions(p);
  addCameraOptions(p);
  addPipelineOptions(p, options);
  if (const auto code = parseCommandLine(p, "run", argc, argv, false)) return *code;
  auto sync_mode = p.getChoice("sync", "count", {"count", "software", "usb"});
  if (!sync_mode) return reportFailure("run", sync_mode.status());
  const bool timeline_sync = *sync_mode != "count";
  if (timeline_sync && !p.has("camera")) {
    return reportFailure("run", invalidArgument("--sync " + *sync_mode +
                                                " needs a live --camera (recorded frames have no "
                                                "projector running beside them)"));
  }
  if (timeline_sync && !p.has("sync-latency-ms")) {
    return reportFailure("run", invalidArgument("--sync " + *sync_mode +
                                                " needs --sync-latency-ms: measure it with "
                                                "`fringe calibrate latency --camera ...`"));
  }
  if (Status s = applyCameraConfig(p); !s.isOk()) return reportFailure("run", s);
  const auto source_spec = p.get("source");
  const auto output = p.get("output");
  const bool from_camera = p.has("camera");
  if (!source_spec && !from_camera)
    return reportFailure(
        "run", invalidArgument(
                   "missing --source images:DIR|video:FILE|recording:FILE or --camera v4l2:PATH"));
  if (source_spec && from_camera)
    return reportFailure("run", invalidArgument("give --source or --camera, not both"));
  if (!output || output->empty()) return reportFailure("run", invalidArgument("missing -o DIR"));
  std::string path;
  const bool from_recording = source_spec && source_spec->rfind("recording:", 0) == 0;
  if (from_camera)
    path = *p.get("camera");
  else if (source_spec->rfind("images:", 0) == 0)
    path = source_spec->substr(7);
  else if (source_spec->rfind("video:", 0) == 0)
    path = source_spec->substr(6);
  else if (from_recording)
    path = source_spec->substr(10);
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
  if (!p.has("calib") && !recording)
    return reportFailure(
        "run", invalidArgument("missing --calib FILE (metric decoding needs the rig calibration)"));
  auto rig = p.has("calib") ? io::readCalibration(*p.get("calib"))
                            : io::recordingCalibration(recording->contents());
  if (!rig) return reportFailure("run", rig.status());
  auto setting = [&](const char* option, const char* key) {
    if (!p.has(option) && recorded_settings.contains(key)) {
      const auto& v = recorded_settings[key];
      // Unbound options only: read, and range-checked, like typed values later.
      (void)p.set(option, v.is_string() ? v.get<std::string>() : v.dump());
    }
  };
  setting("method", "method");
  setting("period", "period");
  setting("z-min", "z_min_mm");
  setting("z-max", "z_max_mm");
  capture::ImageSequenceOptions seq;
  auto rate = p.getInt("frames-per-pattern", 1, 1, 1000);
  auto first = p.getInt("first-phase", 0, 0, 1 << 30);
  auto method = p.getChoice("method", "geometric", {"geometric", "marker"});
  auto period = p.getDouble("period", 20.0, 3.0, 65536.0);
  auto z_min = p.getDouble("z-min", 400.0, 1e-3, 1e7);
  auto z_max = p.getDouble("z-max", 2000.0, 1e-3, 1e7);
  for (const Status* s : {&rate.status(), &first.status(), &method.status(), &period.status(),
                          &z_min.status(), &z_max.status()}) {
    if (!s->isOk()) return reportFailure("run", *s);
  }
  seq.frames_per_pattern = *rate;
  seq.first_phase_frame = *first;
  auto seconds = p.getDouble("seconds", 0.0, 0.0, 1e9);
  if (!seconds) return reportFailure("run", seconds.status());
  std::unique_ptr<capture::FrameSource> source;
  if (recording) {
    source = std::move(recording);
  } else if (from_camera) {
    auto opened = openCameraFrom(p, *rate, *first);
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
    auto opened = capture::ImageSequenceSource::open(path, seq);
    if (!opened) return reportFailure("run", opened.status());
    source = std::move(opened.value());
  }
  options.decode.patterns.method =
      *method == "marker" ? decode::AbsoluteMethod::kMarker : decode::AbsoluteMethod::kGeometric;
  options.decode.patterns.period = *period;
  options.decode.patterns.projector_width = rig->projector.width;
  options.decode.patterns.projector_height = rig->projector.height;
  options.decode.z_min = *z_min;
  options.decode.z_max = *z_max;
  if (Status s = pipelineOptionsFrom(p, options, *output); !s.isOk())
    return reportFailure("run", s);
  if (!options.recording.path.empty()) {
    auto yaml = calibrationYaml(*rig);
    if (!yaml) return reportFailure("run", yaml.status());
    options.recording.calibration_yaml = *yaml;
    options.recording.configuration_json =
        pipeline::withPipelineSettings(nlohmann::json{{"command", "run"},
                                                      {"source", source_spec ? *source_spec : path},
                                                      {"method", *method},
                                                      {"period", *period},
                                                      {"z_min_mm", *z_min},
                                                      {"z_max_mm", *z_max}},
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
  if (timeline_sync) {
    auto monitor = p.getInt("projector-monitor", 0, 0, 64);
    auto hold = p.getInt("hold", 1, 1, 64);
    if (!monitor) return reportFailure("run", monitor.status());
    if (!hold) return reportFailure("run", hold.status());
    auto match = matchOptionsFrom(p, 0.0);
    if (!match) return reportFailure("run", match.status());
    auto made_sequence = sync::PatternSequence::create(3, *hold);
    if (!made_sequence) return reportFailure("run", made_sequence.status());
    sequence = *made_sequence;
    auto set = decode::generatePatternSet(options.decode.patterns);
    if (!set) return reportFailure("run", set.status());
    std::vector<Image<uint8_t>> screens = decode::quantizePatterns(*set);
    auto patch = p.getInt("sync-patch", 0, 0, 4096);
    if (!patch) return reportFailure("run", patch.status());
    render::ProjectorOptions po;
    po.monitor = *monitor;
    po.fullscreen = !p.has("projector-windowed");
    po.timeline = &software_flips;
    po.sync_patch = *patch;
    auto window = render::ProjectorWindow::open(screens, po);
    if (!window) return reportFailure("run", window.status());
    projector = std::move(window.value());
    const double refresh = 60.0;  // refined by the window's own measurement as it runs
    printExposureAdvice("run",
                        {refresh, *hold,
                         source->format().frames_per_second > 0 ? source->format().frames_per_second
                                                                : refresh / *hold,
                         match->exposure_s, match->timing_sigma_s, *sync_mode != "usb"});
    const sync::FlipTimeline* matched = &software_flips;
    if (*sync_mode == "usb") {
      auto usb = syncUsbOptions(p);
      if (!usb) return reportFailure("run", usb.status());
      auto trigger = triggerConfig(p);
      if (!trigger) return reportFailure("run", trigger.status());
      link.emplace(sync::UsbSyncLink::open(*usb));
      if (!*link) return reportFailure("run", link->status());
      if (Status st = (**link)->configure(*trigger); !st) return reportFailure("run", st);
      if (Status st = (**link)->start(); !st) return reportFailure("run", st);
      fuser = std::make_unique<sync::HardwareFlipPump>(***link, software_flips, hardware_flips,
                                                       1.0 / refresh);
      matched = &hardware_flips;
    }
    auto matcher = sync::FrameMatcher::create(*match);
    if (!matcher) return reportFailure("run", matcher.status());
    assigner = std::make_shared<pipeline::TimelineAssigner>(*matched, std::move(matcher.value()));
    options.assign_patterns = [assigner](Frame& f) { assigner->assign(f); };
  }
  auto pipe = pipeline::Pipeline::create(std::move(source), *rig, options);
  if (!pipe) return reportFailure("run", pipe.status());
  std::printf("run: %s -> %s\n", described.c_str(),
              options.output_dir.empty() ? "no disk output" : output->c_str());
  std::fflush(stdout);  // a log that follows the run sees it start
  auto preview = openPreview(p, rig->camera, float(*z_min), float(*z_max));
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
  loop_options.quiet = p.has("quiet");
  loop_options.seconds_limit = *seconds;
  loop_options.preview = preview->get();
  loop_options.record_path = options.recording.path;
  loop_options.tick = tick;
  const auto totals = pipeline::runToEnd(**pipe, loop_options);
  if (fuser) fuser->stop();
  if (Status s = saveScreenshot(p, preview->get()); !s.isOk()) return reportFailure("run", s);
  preview->reset();
  pipeline::printSummary("run", totals, *output);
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
  summary["source"] = source_spec ? *source_spec : path;
  if (const auto counters = (*pipe)->source().counters(); !counters.empty()) {
    nlohmann::json camera = nlohmann::json::object();
    for (const auto& [name, value] : counters) camera[name] = value;
    summary["camera"] = camera;
    std::printf("run: camera %s\n", camera.dump().c_str());
  }
  std::error_code ec;
  std::filesystem::create_directories(*output, ec);
  const Status written = io::writeFileAtomically(
      (std::filesystem::path(*output) / "summary.json").string(), summary.dump(2) + "\n");
  if (!written.isOk()) return reportFailure("run", written);
  return pipeline::exitCodeFor(totals);
}

}  // namespace fringe::tools
