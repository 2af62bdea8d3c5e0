// The options `fringe demo`, `run` and `record` share (see live_options.h).
#include "live_options.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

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
#include "preview_options.h"
#include "sync_options.h"

namespace fringe::tools {

void addRecordingFormatOptions(ArgParser& p, io::RecorderOptions& r) {
  p.bindChoice<io::DepthEncoding>(
      "record-depth", r.depth_encoding,
      {{"f32", io::DepthEncoding::kFloatMetres}, {"u16", io::DepthEncoding::kUint16}},
      "depth as float32 metres (32FC1) or 16-bit counts (16UC1) of --record-depth-scale");
  p.bind("record-depth-scale", r.depth_scale_mm, "MM",
         "with --record-depth u16: millimetres per count (1 = what ROS assumes)");
  auto name = [](io::mcap::Compression c) {
    return c == io::mcap::Compression::kNone ? std::string("none") : io::mcap::toString(c);
  };
  p.bindWith("record-compression", "DEPTH,IMAGES[,POINTS]",
             "chunk compression (zstd|lz4|none) for depth+confidence, for texture+raw and for the "
             "point cloud (one name: all)",
             name(r.depth_compression) + "," + name(r.image_compression) + "," +
                 name(r.points_compression),
             [&r, name](const std::string& text) {
               std::vector<std::string> parts;
               for (std::size_t from = 0;;) {
                 const std::size_t comma = text.find(',', from);
                 parts.push_back(text.substr(from, comma - from));
                 if (comma == std::string::npos) break;
                 from = comma + 1;
               }
               if (parts.size() == 1) parts.assign(3, parts.front());
               if (parts.size() == 2) parts.push_back(name(r.points_compression));
               if (parts.size() != 3 || !io::mcap::parseCompression(parts[0], r.depth_compression) ||
                   !io::mcap::parseCompression(parts[1], r.image_compression) ||
                   !io::mcap::parseCompression(parts[2], r.points_compression))
                 return invalidArgument(
                     "--record-compression takes DEPTH,IMAGES[,POINTS] from zstd, lz4, none (got \"" +
                     text + "\")");
               return Status::ok();
             });
}

void addPipelineOptions(ArgParser& p, LiveOptions& live) {
  pipeline::PipelineOptions& o = live.pipeline;
  io::RecorderOptions& r = o.recording;
  // Two decode threads where the machine has two cores: the tracked default splits each window
  // across them (lower latency; 1280x1024 holds 60 fps only so on two cores).
  o.workers = std::clamp(int(std::thread::hardware_concurrency()), 1, 2);
  p.bind("workers", o.workers, "N", "decode threads");
  p.bindChoice("split-windows", o.split_windows,
               {{"auto", pipeline::PipelineOptions::WindowSplit::kAuto},
                {"on", pipeline::PipelineOptions::WindowSplit::kSplit},
                {"off", pipeline::PipelineOptions::WindowSplit::kWhole}},
               "split each window across the decode threads (lower latency) or decode whole windows "
               "side by side (more frames); auto: split for tracked up to 1280x1024");
  p.bind("ring", o.ring_frames, "FRAMES", "camera ring buffer size");
  p.bindFlag("no-write", live.no_write, "decode only: do not write the depth sequence");
  p.bind("record", r.path, "FILE",
         "also record the depth video into an MCAP file (see fringe info, fringe recover)");
  p.bindFlag("record-raw", r.raw_frames,
             "with --record: also record the raw camera fringe frames (re-decode later: run "
             "--source recording:FILE)");
  p.bindFlag("record-points", r.point_cloud,
             "with --record: also record the point cloud (sensor_msgs/PointCloud2, ~10x larger)");
  addRecordingFormatOptions(p, r);
  p.bindScaled("record-segment-mb", r.segment_bytes, 1e6, "MB",
               "start a new file (NAME_0.mcap, NAME_1.mcap, ...) at this size");
  p.bindScaled("record-segment-s", r.segment_seconds, 1.0, "SECONDS",
               "start a new file after this much recorded time");
  p.bindScaled("record-memory-mb", r.memory_cap_bytes, 1e6, "MB",
               "cap on the memory the recorder's queue may hold");
  p.bind("record-throttle-ms", r.throttle_ms, "MS",
         "testing aid: make the recorder's disk this slow per frame");
  p.bindFlag("ply", o.write_ply,
             "also write a point cloud per frame (large: about 1.5 GB/s at 1080p 60 fps)");
  p.bindFlag("no-motion-rule", o.motion_rule, "keep pixels that moved within the window", false);
  p.bindScaled("temporal-filter", o.temporal_alpha, 1.0, "ALPHA",
               "smooth depth over time, 0 < ALPHA <= 1 (changes beyond --temporal-gate pass "
               "through)");
  p.bind("temporal-gate", o.temporal_gate_mm, "MM",
         "largest depth change the temporal filter smooths");
  p.bindFlag("self-check", o.self_check,
             "check each frame's pattern from its content: exclude contradicted frames,\n"
             "realign the sequence after a slip (a repeated or vanished frame)");
  p.bindFlag("quiet", live.quiet, "no statistics line each second");
  addPreviewOptions(p, live.preview);
}

Status pipelineOptionsFrom(LiveOptions& live, const std::string& output) {
  pipeline::PipelineOptions& o = live.pipeline;
  o.output_dir = live.no_write ? "" : output;
  // Every range is the options' own check(), run here, before anything renders or opens: the
  // pipeline's stages, and the recorder's settings (its file and frame size come later).
  std::vector<std::string> problems = o.checkStages();
  io::RecorderOptions settings = o.recording;
  if (settings.path.empty()) settings.path = "-";
  settings.width = settings.height = 1;
  for (auto& problem : settings.check()) problems.push_back(std::move(problem));
  if (!problems.empty()) return invalidArgument(joinProblems(problems));
  return Status::ok();
}

// The calibration as the YAML text of its file (for the recording's attachment).
Result<std::string> calibrationYaml(const decode::RigCalibration& rig) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("fringe-calib-" + std::to_string(::getpid()) + ".yml"))
                               .string();
  FRINGE_RETURN_IF_ERROR(io::writeCalibration(path, rig));
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  std::error_code ec;
  std::filesystem::remove(path, ec);
  return text.str();
}

sync::MatchOptions defaultMatchOptions() {
  sync::MatchOptions m;
  m.exposure_s = 4e-3;
  return m;
}

void addSoftwareSyncOptions(ArgParser& p, sync::MatchOptions& m,
                            const std::string& latency_default) {
  p.bindScaled("exposure-ms", m.exposure_s, 1e-3, "MS", "software sync: the camera's exposure");
  // Not bindScaled, which takes no negative value: a flip recorded late (after the camera
  // already sees its pattern) makes the latency negative.
  p.bindWith("sync-latency-ms", "MS",
             "software sync: display-to-camera latency (fringe calibrate latency measures it)",
             latency_default, [&m](const std::string& text) {
               char* end = nullptr;
               const double ms = std::strtod(text.c_str(), &end);
               if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(ms))
                 return invalidArgument("--sync-latency-ms must be a number, got '" + text + "'");
               m.latency_s = ms * 1e-3;
               return Status::ok();
             });
  p.bindScaled("timing-sigma-ms", m.timing_sigma_s, 1e-3, "MS",
               "software sync: flip and camera time uncertainty");
}

void printExposureAdvice(const char* command, const sync::ExposurePlan& plan) {
  const sync::ExposureAdvice advice = sync::adviseExposure(plan);
  for (const auto& n : advice.notes) std::printf("%s: exposure: %s\n", command, n.c_str());
  for (const auto& w : advice.warnings) std::printf("%s: WARNING: %s\n", command, w.c_str());
}

}  // namespace fringe::tools
