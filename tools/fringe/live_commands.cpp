// `fringe demo` (the virtual rig as a live 60 fps camera through the real-time pipeline, to
// disk) and `fringe run` (a recorded fringe sequence through the same pipeline, offline).
#include <sys/statvfs.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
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
#include "fringe/capture/truth_comparison.h"
#include "fringe/capture/virtual_camera.h"
#include "fringe/core/stop_signal.h"
#include "fringe/io/atomic_file.h"
#include "fringe/io/calibration_file.h"
#include "fringe/io/recording.h"
#include "fringe/io/writers.h"
#include "fringe/render/preview_window.h"
#include "fringe/render/projector_window.h"
#include "fringe/sync/exposure_guidance.h"
#include "fringe/sync/flip_timeline.h"
#include "fringe/sync/pattern_sequence.h"
#include "fringe/sync/usb_link.h"
#include "fringe/sync/hardware_flips.h"
#include "fringe/pipeline/pipeline.h"
#include "preview_options.h"
#include "fringe/capture/recording_source.h"
#include "sync_options.h"
#include "fringe/pipeline/timeline_assigner.h"

namespace fringe::tools {
namespace {

constexpr const char* kDefaultLiveScene = "head at=0,0,800 sway=4,12,0 period=60";

void addPipelineOptions(ArgParser& p) {
  p.option("workers", "N", "decode worker threads", "1");
  p.option("ring", "FRAMES", "camera ring buffer size", "8");
  p.flag("no-write", "decode only: do not write the depth sequence");
  p.option("record", "FILE",
           "also record the depth video into an MCAP file (see fringe info, fringe recover)");
  p.flag("record-raw",
         "with --record: also record the raw camera fringe frames (re-decode later: run --source "
         "recording:FILE)");
  p.flag("record-points",
         "with --record: also record the point cloud (sensor_msgs/PointCloud2, ~10x larger)");
  p.option("record-depth", "f32|u16",
           "depth as float32 metres (32FC1) or 16-bit counts (16UC1) of --record-depth-scale",
           "f32");
  p.option("record-depth-scale", "MM",
           "with --record-depth u16: millimetres per count (1 = what ROS assumes)", "1");
  p.option("record-compression", "DEPTH,IMAGES",
           "chunk compression (zstd|lz4|none) for depth+confidence and for texture+raw",
           "zstd,lz4");
  p.option("record-segment-mb", "MB",
           "start a new file (NAME_0.mcap, NAME_1.mcap, ...) at this size", "off");
  p.option("record-segment-s", "SECONDS", "start a new file after this much recorded time", "off");
  p.option("record-memory-mb", "MB", "cap on the memory the recorder's queue may hold", "off");
  p.option("record-throttle-ms", "MS", "testing aid: make the recorder's disk this slow per frame",
           "0");
  p.flag("ply", "also write a point cloud per frame (large: about 1.5 GB/s at 1080p 60 fps)");
  p.flag("no-motion-rule", "keep pixels that moved within the window");
  p.option("temporal-filter", "ALPHA",
           "smooth depth over time, 0 < ALPHA <= 1 (changes beyond --temporal-gate pass through)",
           "off");
  p.option("temporal-gate", "MM", "largest depth change the temporal filter smooths", "4");
  p.flag("self-check",
         "check each frame's pattern from its content: exclude contradicted frames,\n"
         "realign the sequence after a slip (a repeated or vanished frame)");
  p.flag("quiet", "no statistics line each second");
  addPreviewOptions(p);
}

Status recorderOptionsFrom(const ArgParser& p, io::RecorderOptions& r) {
  if (p.has("record")) r.path = *p.get("record");
  auto throttle = p.getInt("record-throttle-ms", 0, 0, 10000);
  FRINGE_RETURN_IF_ERROR(throttle.status());
  r.throttle_ms = *throttle;
  r.point_cloud = p.has("record-points");
  r.raw_frames = p.has("record-raw");
  auto depth = p.getChoice("record-depth", "f32", {"f32", "u16"});
  FRINGE_RETURN_IF_ERROR(depth.status());
  r.depth_encoding = *depth == "u16" ? io::DepthEncoding::kUint16 : io::DepthEncoding::kFloatMetres;
  auto scale = p.getDouble("record-depth-scale", 1.0, 1e-4, 1000.0);
  FRINGE_RETURN_IF_ERROR(scale.status());
  r.depth_scale_mm = *scale;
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
  if (p.has("record-segment-mb")) {
    auto mb = p.getDouble("record-segment-mb", 0.0, 1.0, 1e7);
    FRINGE_RETURN_IF_ERROR(mb.status());
    r.segment_bytes = uint64_t(*mb * 1e6);
  }
  if (p.has("record-segment-s")) {
    auto seconds = p.getDouble("record-segment-s", 0.0, 0.1, 1e7);
    FRINGE_RETURN_IF_ERROR(seconds.status());
    r.segment_seconds = *seconds;
  }
  if (p.has("record-memory-mb")) {
    auto mb = p.getDouble("record-memory-mb", 0.0, 1.0, 1e6);
    FRINGE_RETURN_IF_ERROR(mb.status());
    r.memory_cap_bytes = std::size_t(*mb * 1e6);
  }
  return Status::ok();
}

// The run configuration a recording keeps (configuration.json): the command's own settings
// plus every pipeline and recorder option, so a take says exactly how it was made.
nlohmann::json withPipelineSettings(nlohmann::json j, const pipeline::PipelineOptions& o) {
  const io::RecorderOptions& r = o.recording;
  j["pipeline"] = {{"workers", o.workers},
                   {"ring_frames", o.ring_frames},
                   {"motion_rule", o.motion_rule},
                   {"motion_reject_radians", o.decode.motion_reject_radians},
                   {"temporal_filter_alpha", o.temporal_alpha},
                   {"temporal_gate_mm", o.temporal_gate_mm},
                   {"self_check", o.self_check},
                   {"depth_sequence_dir", o.output_dir},
                   {"ply", o.write_ply}};
  j["recorder"] = {
      {"raw_frames", r.raw_frames},
      {"point_cloud", r.point_cloud},
      {"depth_encoding", r.depth_encoding == io::DepthEncoding::kUint16 ? "16UC1" : "32FC1 m"},
      {"depth_scale_mm", r.depth_scale_mm},
      {"depth_compression", io::mcap::toString(r.depth_compression)},
      {"image_compression", io::mcap::toString(r.image_compression)},
      {"segment_bytes", r.segment_bytes},
      {"segment_seconds", r.segment_seconds},
      {"memory_cap_bytes", r.memory_cap_bytes},
      {"sync_every_frames", r.sync_every_frames}};
  return j;
}

Status pipelineOptionsFrom(const ArgParser& p, pipeline::PipelineOptions& o,
                           const std::string& output) {
  auto workers = p.getInt("workers", 1, 1, 16);
  auto ring = p.getInt("ring", 8, 2, 1024);
  FRINGE_RETURN_IF_ERROR(workers.status());
  FRINGE_RETURN_IF_ERROR(ring.status());
  o.workers = *workers;
  o.ring_frames = std::size_t(*ring);
  o.output_dir = p.has("no-write") ? "" : output;
  FRINGE_RETURN_IF_ERROR(recorderOptionsFrom(p, o.recording));
  o.write_ply = p.has("ply");
  o.motion_rule = !p.has("no-motion-rule");
  if (p.has("temporal-filter")) {
    auto alpha = p.getDouble("temporal-filter", 0.0, 0.01, 1.0);
    FRINGE_RETURN_IF_ERROR(alpha.status());
    o.temporal_alpha = *alpha;
  }
  auto gate = p.getDouble("temporal-gate", 4.0, 0.01, 1000.0);
  FRINGE_RETURN_IF_ERROR(gate.status());
  o.temporal_gate_mm = *gate;
  o.self_check = p.has("self-check");
  return Status::ok();
}

std::string statsLine(const pipeline::Pipeline& pipe, const pipeline::PipelineTotals& now,
                      const pipeline::PipelineTotals& before, double dt) {
  char line[640];
  const uint64_t drops =
      now.ring_full + now.pool_exhausted + now.decode_failed + now.depth_pool_exhausted;
  int n = std::snprintf(
      line, sizeof(line),
      "%6.1f s  camera %5.1f fps  depth %5.1f fps  ring %zu  writer %zu  dropped %llu (ring %llu, "
      "pool "
      "%llu, writer %llu)  restarts %llu  decode p50 %.2f p99 %.2f ms  latency p50 %.2f p99 %.2f "
      "ms",
      now.seconds, double(now.source_frames - before.source_frames) / dt,
      double(now.depth_frames - before.depth_frames) / dt, pipe.ringDepth(), pipe.writerDepth(),
      static_cast<unsigned long long>(drops), static_cast<unsigned long long>(now.ring_full),
      static_cast<unsigned long long>(now.pool_exhausted),
      static_cast<unsigned long long>(now.writer.dropped_queue_full),
      static_cast<unsigned long long>(now.window.restarts_gap + now.window.restarts_pattern),
      now.decode_p50_ms, now.decode_p99_ms, now.latency_p50_ms, now.latency_p99_ms);
  if (now.has_recorder && n > 0 && std::size_t(n) < sizeof(line)) {
    std::snprintf(line + n, sizeof(line) - std::size_t(n),
                  "  recorded %llu (durable %llu, dropped %llu)",
                  static_cast<unsigned long long>(now.recorder.recorded),
                  static_cast<unsigned long long>(now.recorder.durable),
                  static_cast<unsigned long long>(now.recorder.dropped_queue_full));
  }
  return line;
}

// Runs the pipeline until its source ends, the time is up or a signal arrives; prints the
// statistics once a second.
// The preview's heads-up lines: rates, drops by reason, latency, the recorder and its disk.
std::vector<std::string> hudLines(const pipeline::Pipeline& pipe,
                                  const pipeline::PipelineTotals& now,
                                  const pipeline::PipelineTotals& before, double dt,
                                  const render::PreviewWindow& preview,
                                  const std::string& record_path) {
  char line[256];
  std::vector<std::string> out;
  std::snprintf(line, sizeof(line),
                "camera %5.1f fps   depth %5.1f fps   preview drew %llu, skipped %llu",
                dt > 0 ? double(now.source_frames - before.source_frames) / dt : 0.0,
                dt > 0 ? double(now.depth_frames - before.depth_frames) / dt : 0.0,
                static_cast<unsigned long long>(preview.stats().drawn),
                static_cast<unsigned long long>(preview.stats().skipped));
  out.push_back(line);
  std::snprintf(
      line, sizeof(line),
      "dropped: ring %llu  no buffer %llu  decode %llu  writer %llu  restarts %llu",
      static_cast<unsigned long long>(now.ring_full),
      static_cast<unsigned long long>(now.pool_exhausted),
      static_cast<unsigned long long>(now.decode_failed + now.depth_pool_exhausted),
      static_cast<unsigned long long>(now.writer.dropped_queue_full +
                                      now.recorder.dropped_queue_full),
      static_cast<unsigned long long>(now.window.restarts_gap + now.window.restarts_pattern));
  out.push_back(line);
  std::snprintf(line, sizeof(line), "latency p50 %.1f p99 %.1f ms   decode p50 %.1f ms",
                now.latency_p50_ms, now.latency_p99_ms, now.decode_p50_ms);
  out.push_back(line);
  if (now.has_recorder) {
    struct statvfs fs {};
    const std::string dir = std::filesystem::path(record_path).parent_path().string();
    const double free_gb = statvfs(dir.empty() ? "." : dir.c_str(), &fs) == 0
                               ? double(fs.f_bavail) * double(fs.f_frsize) / 1e9
                               : -1.0;
    std::snprintf(line, sizeof(line), "REC %llu frames (durable %llu)   disk free %.1f GB",
                  static_cast<unsigned long long>(now.recorder.recorded),
                  static_cast<unsigned long long>(now.recorder.durable), free_gb);
    out.push_back(line);
  } else {
    out.push_back("not recording");
  }
  (void)pipe;
  return out;
}

// `tick`, when given, runs once per loop turn on this (the main) thread in place of the idle
// sleep — the projector loop: one flip per call, blocking to the vsync; false stops the run.
pipeline::PipelineTotals runToEnd(pipeline::Pipeline& pipe, bool quiet, double seconds_limit,
                                  decode::SharedDepthFrame* last_frame,
                                  render::PreviewWindow* preview = nullptr,
                                  const std::string& record_path = "",
                                  const std::function<bool(std::string&)>& tick = {}) {
  StopSignals signals;
  pipe.start();
  Stopwatch clock;
  pipeline::PipelineTotals before = pipe.snapshot();
  double last_print = 0.0;
  bool asked = false;
  pipeline::PipelineTotals hud_before = before;
  std::vector<std::string> hud;
  double last_hud = 0.0;
  while (!pipe.finished()) {
    if (preview) {
      // The preview takes the newest depth frame when it has time; the pipeline never waits.
      const double t = clock.elapsedMs() / 1000.0;
      if (hud.empty() || t - last_hud >= 0.5) {
        const auto now = pipe.snapshot();
        hud = hudLines(pipe, now, hud_before, t - last_hud, *preview, record_path);
        hud_before = now;
        last_hud = t;
      }
      preview->show(pipe.latest(), hud);
      if (!asked && preview->closeRequested()) {
        pipe.requestStop("preview window closed");
        asked = true;
      }
      if (!tick) std::this_thread::sleep_for(std::chrono::milliseconds(8));
    } else if (!tick) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (tick) {
      std::string why;
      if (!tick(why) && !asked) {
        pipe.requestStop(why);
        asked = true;
      }
    }
    if (!asked && signals.stopRequested()) {
      pipe.requestStop(signals.reason());
      asked = true;
    }
    if (!asked && seconds_limit > 0 && clock.elapsedMs() > seconds_limit * 1000.0) {
      pipe.requestStop("time limit");
      asked = true;
    }
    const double t = clock.elapsedMs() / 1000.0;
    if (!quiet && t - last_print >= 1.0) {
      const auto now = pipe.snapshot();
      std::printf("%s\n", statsLine(pipe, now, before, t - last_print).c_str());
      std::fflush(stdout);
      before = now;
      last_print = t;
    }
    if (last_frame) {
      if (auto latest = pipe.latest()) *last_frame = latest;
    }
  }
  return pipe.stop();
}

nlohmann::json totalsJson(const pipeline::PipelineTotals& t) {
  const auto& w = t.window;
  nlohmann::json j = {
      {"seconds", t.seconds},
      {"stop_reason", t.stop_reason},
      {"frames_in", t.source_frames},
      {"depth_frames_out", t.depth_frames},
      {"dropped",
       {{"ring_full", t.ring_full},
        {"pool_exhausted", t.pool_exhausted},
        {"unknown_pattern", w.unknown_pattern},
        {"decode_failed", t.decode_failed},
        {"depth_pool_exhausted", t.depth_pool_exhausted}}},
      {"window",
       {{"frames", w.frames},
        {"windows", w.windows},
        {"filling_after_start", w.filling_after_start},
        {"filling_after_gap", w.filling_after_gap},
        {"filling_after_pattern_mismatch", w.filling_after_pattern},
        {"restarts_sequence_gap", w.restarts_gap},
        {"restarts_pattern_mismatch", w.restarts_pattern}}},
      {"motion_rejected_pixels", t.motion_rejected_pixels},
      {"decode_ms", {{"p50", t.decode_p50_ms}, {"p99", t.decode_p99_ms}}},
      {"camera_to_depth_latency_ms", {{"p50", t.latency_p50_ms}, {"p99", t.latency_p99_ms}}},
      {"accounts_for_every_frame", t.accountsForEveryFrame()},
      {"accounting",
       "frames_in = ring_full + pool_exhausted + window.frames; window.frames = windows + filling "
       "+ "
       "unknown_pattern; windows = depth_frames_out + decode_failed + depth_pool_exhausted"}};
  if (t.has_recorder) {
    j["recorder"] = {{"recorded", t.recorder.recorded},
                     {"durable", t.recorder.durable},
                     {"dropped_queue_full", t.recorder.dropped_queue_full},
                     {"not_recorded_after_error", t.recorder.not_recorded_after_error},
                     {"bytes", t.recorder.bytes},
                     {"closed_cleanly", t.recorder.closed_cleanly},
                     {"raw_recorded", t.recorder.raw_recorded},
                     {"raw_dropped", t.recorder.raw_dropped},
                     {"files", t.recorder.files},
                     {"writer_cpu_seconds", t.recorder.writer_cpu_seconds},
                     {"error", t.recorder.error}};
  }
  if (t.has_writer) {
    j["writer"] = {{"written", t.writer.written},
                   {"dropped_queue_full", t.writer.dropped_queue_full},
                   {"not_written_after_error", t.writer.not_written_after_error},
                   {"bytes", t.writer.bytes},
                   {"error", t.writer.error}};
  }
  if (t.has_self_check) {
    const auto& c = t.self_check;
    j["self_check"] = {{"checked", c.checked},           {"confirmed", c.confirmed},
                       {"contradicted", c.contradicted}, {"unclear", c.unclear},
                       {"excluded", c.excluded},         {"realignments", c.realignments}};
  }
  if (!t.source_error.empty()) j["source_error"] = t.source_error;
  nlohmann::json edges = nlohmann::json::array();
  for (const auto& e : t.edges()) {
    nlohmann::json dropped = nlohmann::json::object();
    for (const auto& [reason, n] : e.dropped) dropped[reason] = n;
    edges.push_back({{"edge", e.name},
                     {"produced", e.produced},
                     {"consumed", e.consumed},
                     {"dropped", dropped}});
  }
  j["edges"] = edges;
  return j;
}

void printSummary(const char* command, const pipeline::PipelineTotals& t,
                  const std::string& output) {
  const auto& w = t.window;
  std::printf(
      "%s: %llu camera frames in %.1f s -> %llu depth frames (%.1f fps); dropped: %llu ring full, "
      "%llu no "
      "buffer, %llu unknown pattern, %llu decode failed; %llu frames filled restarted windows "
      "(%llu gaps, %llu "
      "pattern mismatches); latency p50 %.2f ms p99 %.2f ms; stopped: %s\n",
      command, static_cast<unsigned long long>(t.source_frames), t.seconds,
      static_cast<unsigned long long>(t.depth_frames),
      t.seconds > 0 ? double(t.depth_frames) / t.seconds : 0.0,
      static_cast<unsigned long long>(t.ring_full),
      static_cast<unsigned long long>(t.pool_exhausted),
      static_cast<unsigned long long>(w.unknown_pattern),
      static_cast<unsigned long long>(t.decode_failed),
      static_cast<unsigned long long>(w.fillingTotal()),
      static_cast<unsigned long long>(w.restarts_gap),
      static_cast<unsigned long long>(w.restarts_pattern), t.latency_p50_ms, t.latency_p99_ms,
      t.stop_reason.c_str());
  if (t.has_self_check) {
    const auto& c = t.self_check;
    std::printf(
        "%s: self-check: %llu frames checked, %llu confirmed, %llu unclear, %llu "
        "contradicted (%llu excluded), %llu realignments\n",
        command, static_cast<unsigned long long>(c.checked),
        static_cast<unsigned long long>(c.confirmed), static_cast<unsigned long long>(c.unclear),
        static_cast<unsigned long long>(c.contradicted),
        static_cast<unsigned long long>(c.excluded),
        static_cast<unsigned long long>(c.realignments));
  }
  if (t.has_writer) {
    std::printf("%s: wrote %llu depth frames (%.1f MB) to %s", command,
                static_cast<unsigned long long>(t.writer.written), double(t.writer.bytes) / 1e6,
                output.c_str());
    if (t.writer.dropped_queue_full) {
      std::printf("; %llu not written, the disk fell behind",
                  static_cast<unsigned long long>(t.writer.dropped_queue_full));
    }
    std::printf("\n");
    if (!t.writer.error.empty()) {
      std::fprintf(
          stderr, "fringe %s: writing stopped: %s (%llu frames kept, every one complete)\n",
          command, t.writer.error.c_str(), static_cast<unsigned long long>(t.writer.written));
    }
  }
  if (t.has_recorder) {
    std::printf(
        "%s: recorded %llu depth frames (%.1f MB in %llu file%s, writer CPU %.2f s)%s\n", command,
        static_cast<unsigned long long>(t.recorder.recorded), double(t.recorder.bytes) / 1e6,
        static_cast<unsigned long long>(t.recorder.segments), t.recorder.segments == 1 ? "" : "s",
        t.recorder.writer_cpu_seconds, t.recorder.closed_cleanly ? ", closed cleanly" : "");
    if (t.recorder.raw_submitted > 0) {
      std::printf("%s: recorded %llu raw camera frames (%llu not recorded: the disk fell behind)\n",
                  command, static_cast<unsigned long long>(t.recorder.raw_recorded),
                  static_cast<unsigned long long>(t.recorder.raw_dropped));
    }
    if (t.recorder.dropped_queue_full) {
      std::printf(
          "%s: %llu depth frames not recorded, the disk fell behind (recorded as an event)\n",
          command, static_cast<unsigned long long>(t.recorder.dropped_queue_full));
    }
    if (!t.recorder.error.empty()) {
      std::fprintf(stderr, "fringe %s: recording stopped: %s (%llu frames kept; %s)\n", command,
                   t.recorder.error.c_str(), static_cast<unsigned long long>(t.recorder.recorded),
                   t.recorder.closed_cleanly ? "the file is closed and complete up to there"
                                             : "fringe recover rebuilds the file's index");
    }
  }
  if (!t.accountsForEveryFrame())
    std::fprintf(stderr, "fringe %s: internal error: the frame accounting does not add up\n",
                 command);
}

int exitCodeFor(const pipeline::PipelineTotals& t) {
  if (!t.source_error.empty()) return 1;
  if (!t.writer.error.empty()) return 1;
  if (!t.recorder.error.empty()) return 1;
  if (t.stop_reason.rfind("interrupted", 0) == 0) return 130;
  if (t.stop_reason.rfind("terminated", 0) == 0) return 143;
  return t.accountsForEveryFrame() ? 0 : 1;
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
  if (const auto errors = m.check(); !errors.empty()) return invalidArgument(errors.front());
  return m;
}

void printExposureAdvice(const char* command, const sync::ExposurePlan& plan) {
  const sync::ExposureAdvice advice = sync::adviseExposure(plan);
  for (const auto& n : advice.notes) std::printf("%s: exposure: %s\n", command, n.c_str());
  for (const auto& w : advice.warnings) std::printf("%s: WARNING: %s\n", command, w.c_str());
}

void printSyncSummary(const char* command, const pipeline::TimelineAssigner::Stats& s,
                      nlohmann::json& summary) {
  using sync::MatchStatus;
  auto n = [&](MatchStatus m) {
    return static_cast<unsigned long long>(s.by_status[std::size_t(m)]);
  };
  std::printf(
      "%s: sync: %llu frames matched to the flips: %llu assigned, %llu mixed (exposed across a "
      "flip), %llu uncertain (too close to one), %llu duplicates, %llu without projector data; "
      "longest wait for a flip %.1f ms\n",
      command, static_cast<unsigned long long>(s.total()), n(MatchStatus::kAssigned),
      n(MatchStatus::kMixed), n(MatchStatus::kUncertain), n(MatchStatus::kDuplicate),
      n(MatchStatus::kNoProjectorData), s.longest_wait_ms);
  summary["sync"] = {{"frames", s.total()},
                     {"assigned", n(MatchStatus::kAssigned)},
                     {"mixed", n(MatchStatus::kMixed)},
                     {"uncertain", n(MatchStatus::kUncertain)},
                     {"duplicate", n(MatchStatus::kDuplicate)},
                     {"no_projector_data", n(MatchStatus::kNoProjectorData)},
                     {"timed_out", s.timed_out},
                     {"longest_wait_ms", s.longest_wait_ms}};
}

}  // namespace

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
  addPipelineOptions(p);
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
  pipeline::PipelineOptions options;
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
        withPipelineSettings(nlohmann::json{{"command", "demo"},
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
  const auto totals =
      runToEnd(**pipe, p.has("quiet"), 0.0, &last, preview->get(), options.recording.path);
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
  printSummary("demo", totals, out);
  nlohmann::json summary = totalsJson(totals);
  if (assigner) printSyncSummary("demo", assigner->stats(), summary);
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
  return exitCodeFor(totals);
}

int runRun(int argc, char** argv) {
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
  addPipelineOptions(p);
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
      p.set(option, v.is_string() ? v.get<std::string>() : v.dump());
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
  pipeline::PipelineOptions options;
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
        withPipelineSettings(nlohmann::json{{"command", "run"},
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
  const auto totals = runToEnd(**pipe, p.has("quiet"), *seconds, nullptr, preview->get(),
                               options.recording.path, tick);
  if (fuser) fuser->stop();
  if (Status s = saveScreenshot(p, preview->get()); !s.isOk()) return reportFailure("run", s);
  preview->reset();
  printSummary("run", totals, *output);
  if (!totals.source_error.empty())
    std::fprintf(stderr, "fringe run: %s\n", totals.source_error.c_str());
  nlohmann::json summary = totalsJson(totals);
  if (assigner) printSyncSummary("run", assigner->stats(), summary);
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
  return exitCodeFor(totals);
}

}  // namespace fringe::tools
