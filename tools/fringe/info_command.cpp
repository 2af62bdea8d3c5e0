// `fringe info`: what a recording holds: frames per channel, gaps, drops by reason, stop reason.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "args.h"
#include "commands.h"
#include "fringe/io/atomic_file.h"
#include "fringe/io/calibration_file.h"
#include "fringe/io/mcap.h"
#include "fringe/io/recording.h"
#include "fringe/io/writers.h"
#include "recording_summary.h"

namespace fringe::tools {

int runInfo(int argc, char** argv) {
  ArgParser p(
      "info", "FILE [--json]",
      "What a Fringe recording (MCAP) holds: whether it was closed cleanly, duration, frames per\n"
      "channel, gaps and drops by reason, the stop reason, attachments and metadata. Reads the\n"
      "index when the file has one, else scans it (and says so).");
  bool json = false;
  p.bindFlag("json", json, "print one JSON object");
  if (const auto code = parseCommandLine(p, "info", argc, argv, true)) return *code;
  if (p.positionals().size() != 1)
    return reportFailure("info", invalidArgument("give one recording file"));
  const std::string path = p.positionals()[0];
  auto contents = io::mcap::read(path);
  if (!contents) return reportFailure("info", contents.status());
  const auto& c = *contents;
  const Summary s = summarise(c);
  const double seconds = s.last_ns > s.first_ns ? double(s.last_ns - s.first_ns) * 1e-9 : 0.0;
  nlohmann::json j = {
      {"file", path},
      {"closed_cleanly", c.report.has_footer && c.report.has_summary},
      {"read_through_index", c.report.used_index},
      {"profile", c.profile},
      {"library", c.library},
      {"duration_s", seconds},
      {"messages_per_topic", s.per_topic},
      {"chunks_ok", c.report.chunks_ok},
      {"chunks_failing_crc", c.report.chunks_bad_crc},
      {"gaps", {{"events", s.gap_events}, {"camera_frames_without_depth", s.gap_frames}}},
      {"recorder_dropped", s.recorder_drops},
      {"raw_dropped", s.raw_drops},
      {"write_error", s.write_error},
      {"next_segment", s.next_segment},
      {"stop_reason", s.stop_reason},
      {"bytes", c.report.bytes_total}};
  if (!s.totals.is_null()) j["pipeline_totals"] = s.totals;
  if (auto rig = io::recordingCalibration(c)) {
    j["calibration"] = {{"camera",
                         {{"width", rig->camera.width},
                          {"height", rig->camera.height},
                          {"fx", rig->camera.fx},
                          {"fy", rig->camera.fy}}},
                        {"projector",
                         {{"width", rig->projector.width},
                          {"height", rig->projector.height},
                          {"fx", rig->projector.fx},
                          {"fy", rig->projector.fy}}},
                        {"baseline_mm", rig->T.norm()}};
  }
  nlohmann::json attachments = nlohmann::json::array();
  for (const auto& [name, data] : c.attachments)
    attachments.push_back({{"name", name}, {"bytes", data.size()}});
  j["attachments"] = attachments;
  for (const auto& [name, values] : c.metadata) j["metadata"][name] = values;
  if (!c.report.stopped_because.empty() && !c.report.used_index)
    j["scan_stopped"] = c.report.stopped_because;
  if (json) {
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("%s: %s, %.2f s, %.1f MB (%s)\n", path.c_str(),
              j["closed_cleanly"].get<bool>() ? "closed cleanly"
                                              : "NOT closed cleanly (run fringe recover)",
              seconds, double(c.report.bytes_total) / 1e6, c.library.c_str());
  for (const auto& [topic, n] : s.per_topic)
    std::printf("  %-22s %llu messages\n", topic.c_str(), static_cast<unsigned long long>(n));
  std::printf(
      "  gaps: %llu camera frames without depth in %llu gaps; recorder dropped %llu; chunks "
      "failing CRC %llu\n",
      static_cast<unsigned long long>(s.gap_frames), static_cast<unsigned long long>(s.gap_events),
      static_cast<unsigned long long>(s.recorder_drops),
      static_cast<unsigned long long>(c.report.chunks_bad_crc));
  if (s.raw_drops) {
    std::printf("  raw camera frames not recorded (disk behind): %llu\n",
                static_cast<unsigned long long>(s.raw_drops));
  }
  if (!s.write_error.empty()) std::printf("  write error: %s\n", s.write_error.c_str());
  if (!s.stop_reason.empty()) std::printf("  stopped: %s\n", s.stop_reason.c_str());
  if (!s.next_segment.empty()) std::printf("  continues in %s\n", s.next_segment.c_str());
  for (const auto& [name, values] : c.metadata) {
    if (name != "fringe") continue;
    for (const char* key : {"camera_width", "camera_height", "depth_unit", "source", "segment"}) {
      if (const auto it = values.find(key); it != values.end())
        std::printf("  %s: %s\n", key, it->second.c_str());
    }
  }
  if (auto rig = io::recordingCalibration(c)) {
    std::printf(
        "  calibration: camera %dx%d f %.1f px, projector %dx%d f %.1f px, baseline %.1f mm\n",
        rig->camera.width, rig->camera.height, rig->camera.fx, rig->projector.width,
        rig->projector.height, rig->projector.fx, rig->T.norm());
  }
  for (const auto& [name, data] : c.attachments)
    std::printf("  attachment %s (%zu bytes)\n", name.c_str(), data.size());
  if (j.contains("scan_stopped"))
    std::printf("  scan stopped: %s\n", j["scan_stopped"].get<std::string>().c_str());
  return 0;
}

}  // namespace fringe::tools
