// See runner.h.
#include "fringe/pipeline/runner.h"

#include <sys/statvfs.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "fringe/core/clock.h"
#include "fringe/core/stop_signal.h"
#include "fringe/render/preview_window.h"

namespace fringe::pipeline {
namespace {

// The preview's heads-up lines: rates, drops by reason, latency, the recorder and its disk.
std::vector<std::string> hudLines(const Pipeline& pipe, const PipelineTotals& now,
                                  const PipelineTotals& before, double dt,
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

}  // namespace

std::string statisticsLine(const Pipeline& pipe, const PipelineTotals& now,
                           const PipelineTotals& before, double dt) {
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

PipelineTotals runToEnd(Pipeline& pipe, const RunLoopOptions& options) {
  const bool quiet = options.quiet;
  const double seconds_limit = options.seconds_limit;
  decode::SharedDepthFrame* last_frame = options.last_frame;
  render::PreviewWindow* preview = options.preview;
  const std::string& record_path = options.record_path;
  const auto& tick = options.tick;
  StopSignals signals;
  pipe.start();
  Stopwatch clock;
  PipelineTotals before = pipe.snapshot();
  double last_print = 0.0;
  bool asked = false;
  PipelineTotals hud_before = before;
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
      std::printf("%s\n", statisticsLine(pipe, now, before, t - last_print).c_str());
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

nlohmann::json summaryJson(const PipelineTotals& t) {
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

void printSummary(const char* command, const PipelineTotals& t, const std::string& output) {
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

int exitCodeFor(const PipelineTotals& t) {
  if (!t.source_error.empty()) return 1;
  if (!t.writer.error.empty()) return 1;
  if (!t.recorder.error.empty()) return 1;
  if (t.stop_reason.rfind("interrupted", 0) == 0) return 130;
  if (t.stop_reason.rfind("terminated", 0) == 0) return 143;
  return t.accountsForEveryFrame() ? 0 : 1;
}

void printSyncSummary(const char* command, const TimelineAssigner::Stats& s,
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

nlohmann::json withPipelineSettings(nlohmann::json j, const PipelineOptions& o) {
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

}  // namespace fringe::pipeline
