// The options `fringe demo`, `run` and `record` share (see live_options.h).
#include "live_options.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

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

void addPipelineOptions(ArgParser& p, pipeline::PipelineOptions& o) {
  io::RecorderOptions& r = o.recording;
  p.bind("workers", o.workers, "N", "decode worker threads");
  p.bind("ring", o.ring_frames, "FRAMES", "camera ring buffer size");
  p.flag("no-write", "decode only: do not write the depth sequence");
  p.bind("record", r.path, "FILE",
         "also record the depth video into an MCAP file (see fringe info, fringe recover)");
  p.bindFlag("record-raw", r.raw_frames,
             "with --record: also record the raw camera fringe frames (re-decode later: run "
             "--source recording:FILE)");
  p.bindFlag("record-points", r.point_cloud,
             "with --record: also record the point cloud (sensor_msgs/PointCloud2, ~10x larger)");
  p.option("record-depth", "f32|u16",
           "depth as float32 metres (32FC1) or 16-bit counts (16UC1) of --record-depth-scale",
           "f32");
  p.bind("record-depth-scale", r.depth_scale_mm, "MM",
         "with --record-depth u16: millimetres per count (1 = what ROS assumes)");
  p.option("record-compression", "DEPTH,IMAGES",
           "chunk compression (zstd|lz4|none) for depth+confidence and for texture+raw",
           "zstd,lz4");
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
  p.flag("quiet", "no statistics line each second");
  addPreviewOptions(p);
}

Status pipelineOptionsFrom(const ArgParser& p, pipeline::PipelineOptions& o,
                           const std::string& output) {
  io::RecorderOptions& r = o.recording;
  auto depth = p.getChoice("record-depth", "f32", {"f32", "u16"});
  FRINGE_RETURN_IF_ERROR(depth.status());
  r.depth_encoding = *depth == "u16" ? io::DepthEncoding::kUint16 : io::DepthEncoding::kFloatMetres;
  const std::string compression = p.get("record-compression").value_or("zstd,lz4");
  const std::size_t comma = compression.find(',');
  const std::string depth_name = compression.substr(0, comma);
  const std::string image_name =
      comma == std::string::npos ? depth_name : compression.substr(comma + 1);
  if (!io::mcap::parseCompression(depth_name, r.depth_compression) ||
      !io::mcap::parseCompression(image_name, r.image_compression)) {
    return invalidArgument("--record-compression takes DEPTH,IMAGES from zstd, lz4, none (got \"" +
                           compression + "\")");
  }
  o.output_dir = p.has("no-write") ? "" : output;
  // Every range is the options' own check(), run here, before anything renders or opens: the
  // pipeline's stages, and the recorder's settings (its file and frame size come later).
  std::vector<std::string> problems = o.checkStages();
  io::RecorderOptions settings = r;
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

void addSoftwareSyncOptions(ArgParser& p) {
  p.option("exposure-ms", "MS", "software sync: the camera's exposure", "4");
  p.option("sync-latency-ms", "MS",
           "software sync: display-to-camera latency (fringe calibrate latency measures it)");
  p.option("timing-sigma-ms", "MS", "software sync: flip and camera time uncertainty", "0.5");
}

Result<sync::MatchOptions> matchOptionsFrom(const ArgParser& p, double default_latency_ms) {
  sync::MatchOptions m;
  auto exposure = p.getDouble("exposure-ms", 4.0, 0.01, 1000.0);
  auto latency = p.getDouble("sync-latency-ms", default_latency_ms, -1000.0, 1000.0);
  auto sigma = p.getDouble("timing-sigma-ms", 0.5, 0.001, 100.0);
  for (const Status* s : {&exposure.status(), &latency.status(), &sigma.status()}) {
    if (!s->isOk()) return *s;
  }
  m.exposure_s = *exposure * 1e-3;
  m.latency_s = *latency * 1e-3;
  m.timing_sigma_s = *sigma * 1e-3;
  if (const auto errors = m.check(); !errors.empty()) return invalidArgument(joinProblems(errors));
  return m;
}

void printExposureAdvice(const char* command, const sync::ExposurePlan& plan) {
  const sync::ExposureAdvice advice = sync::adviseExposure(plan);
  for (const auto& n : advice.notes) std::printf("%s: exposure: %s\n", command, n.c_str());
  for (const auto& w : advice.warnings) std::printf("%s: WARNING: %s\n", command, w.c_str());
}

}  // namespace fringe::tools
