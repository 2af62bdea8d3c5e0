// `fringe info` and `fringe recover`: what a recording holds, and rebuilding one that was cut
// short (crash, kill, full disk) from its chunks.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <set>
#include <unistd.h>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "args.h"
#include "commands.h"
#include "fringe/io/calibration_file.h"
#include "fringe/io/mcap.h"
#include "fringe/io/recording.h"
#include "fringe/io/atomic_file.h"
#include "fringe/io/writers.h"

namespace fringe::tools {
namespace {

struct Summary {
  std::map<std::string, uint64_t> per_topic;
  uint64_t first_ns = 0, last_ns = 0;
  uint64_t gap_frames = 0, gap_events = 0, recorder_drops = 0, raw_drops = 0;
  std::string stop_reason, write_error, next_segment;
  nlohmann::json totals;
};

Summary summarise(const io::mcap::Contents& c) {
  Summary s;
  bool first = true;
  for (const auto& m : c.messages) {
    const auto it = c.channels.find(m.channel);
    const std::string topic =
        it == c.channels.end() ? "channel " + std::to_string(m.channel) : it->second.topic;
    ++s.per_topic[topic];
    if (topic != "/fringe/events") {
      if (first || m.log_time < s.first_ns) s.first_ns = m.log_time;
      s.last_ns = std::max(s.last_ns, m.log_time);
      first = false;
      continue;
    }
    const auto event =
        nlohmann::json::parse(std::string(m.data.begin(), m.data.end()), nullptr, false);
    if (event.is_discarded()) continue;
    const std::string kind = event.value("kind", "");
    if (kind == "gap") {
      ++s.gap_events;
      s.gap_frames += event.value("count", uint64_t(0));
    } else if (kind == "recorder_drop") {
      s.recorder_drops += event.value("count", uint64_t(0));
    } else if (kind == "raw_drop") {
      s.raw_drops += event.value("count", uint64_t(0));
    } else if (kind == "write_error") {
      s.write_error = event.value("reason", "");
    } else if (kind == "segment_end") {
      s.next_segment = event.value("next", "");
    } else if (kind == "stop") {
      s.stop_reason = event.value("reason", "");
      if (event.contains("totals")) s.totals = event["totals"];
    }
  }
  return s;
}

}  // namespace

int runExport(int argc, char** argv) {
  ArgParser p("export", "FILE --to exr|png16|ply|obj -o DIR [--range FIRST:LAST]",
              "Writes the depth frames of a recording as files other tools read: exr (Z in mm and\n"
              "confidence: Blender, Houdini, TouchDesigner, Nuke), png16 (depth in mm as 16-bit PNG with its\n"
              "scale in a text chunk), ply (point cloud in mm: MeshLab, CloudCompare, Open3D) or obj (grid\n"
              "mesh in mm). ply and obj use the calibration stored in the recording. Files are named by\n"
              "camera frame number; --range keeps camera frames FIRST..LAST.");
  p.option("to", "exr|png16|ply|obj", "output format", "exr");
  p.option("output", "DIR", "output folder");
  p.alias('o', "output");
  p.option("range", "FIRST:LAST", "camera frame numbers to export (inclusive)", "all");
  if (const auto code = parseCommandLine(p, "export", argc, argv, true)) return *code;
  if (p.positionals().size() != 1) return reportFailure("export", invalidArgument("give one recording file"));
  const auto output = p.get("output");
  if (!output || output->empty()) return reportFailure("export", invalidArgument("missing -o DIR"));
  auto format = p.getChoice("to", "exr", {"exr", "png16", "ply", "obj"});
  if (!format) return reportFailure("export", format.status());
  uint64_t first = 0, last = UINT64_MAX;
  if (p.has("range")) {
    const std::string r = *p.get("range");
    const auto colon = r.find(':');
    char* end = nullptr;
    if (colon == std::string::npos) return reportFailure("export", invalidArgument("--range must be FIRST:LAST"));
    first = std::strtoull(r.substr(0, colon).c_str(), &end, 10);
    last = std::strtoull(r.substr(colon + 1).c_str(), &end, 10);
    if (last < first) return reportFailure("export", invalidArgument("--range: LAST is before FIRST"));
  }
  auto contents = io::mcap::read(p.positionals()[0]);
  if (!contents) return reportFailure("export", contents.status());
  std::map<uint16_t, std::string> topic;
  for (const auto& [id, ch] : contents->channels) topic[id] = ch.topic;
  // Geometry for ply/obj: the recording's own calibration.
  Image<float> ray_x, ray_y;
  if (*format == "ply" || *format == "obj") {
    auto rig = io::recordingCalibration(*contents);
    if (!rig) return reportFailure("export", badInput(rig.status().message() + "; export it as exr or png16"));
    ray_x.reset(rig->camera.width, rig->camera.height);
    ray_y.reset(rig->camera.width, rig->camera.height);
    for (int y = 0; y < rig->camera.height; ++y) {
      for (int x = 0; x < rig->camera.width; ++x) {
        const Eigen::Vector2d n = rig->camera.pixelToNormalised({double(x), double(y)});
        ray_x.at(x, y) = float(n.x());
        ray_y.at(x, y) = float(n.y());
      }
    }
  }
  if (Status s = io::prepareOutputDirectory(*output); !s.isOk()) return reportFailure("export", s);
  uint64_t written = 0;
  Image<float> depth, confidence, x_mm, y_mm;
  std::vector<decode::CloudPoint> cloud;
  for (const auto& m : contents->messages) {
    if (topic[m.channel] != "/fringe/depth" || m.sequence < first || m.sequence > last) continue;
    io::ImageMessage image;
    if (!io::parseImage(m.data, image))
      return reportFailure("export", badInput("depth message of frame " + std::to_string(m.sequence) + " is not an Image"));
    if (Status s = io::depthMillimetres(image, contents->channels.at(m.channel), depth); !s.isOk())
      return reportFailure("export", badInput("frame " + std::to_string(m.sequence) + ": " + s.message()));
    const int w = depth.width(), h = depth.height();
    char name[64];
    const std::filesystem::path dir(*output);
    Status status;
    if (*format == "exr") {
      std::snprintf(name, sizeof(name), "depth-%08u.exr", m.sequence);
      status = io::writeExr((dir / name).string(), {{"Z", depth.cview()}});
    } else if (*format == "png16") {
      std::snprintf(name, sizeof(name), "depth-%08u.png", m.sequence);
      auto enc = io::writeDepthPng16((dir / name).string(), depth.cview(), "mm");
      status = enc ? Status::ok() : enc.status();
    } else {
      if (ray_x.width() != w || ray_x.height() != h) {
        return reportFailure("export", badInput("the recording's calibration does not match its " + std::to_string(w) + "x" +
                                                    std::to_string(h) + " depth frames"));
      }
      x_mm.reset(w, h);
      y_mm.reset(w, h);
      cloud.clear();
      for (std::size_t i = 0; i < depth.pixelCount(); ++i) {
        const float z = depth.data()[i];
        x_mm.data()[i] = z * ray_x.data()[i];
        y_mm.data()[i] = z * ray_y.data()[i];
        if (std::isfinite(z)) cloud.push_back({x_mm.data()[i], y_mm.data()[i], z, 200, 200, 200, 0});
      }
      if (*format == "ply") {
        std::snprintf(name, sizeof(name), "cloud-%08u.ply", m.sequence);
        status = io::writePly((dir / name).string(), cloud.data(), cloud.size(), false);
      } else {
        std::snprintf(name, sizeof(name), "mesh-%08u.obj", m.sequence);
        auto mesh = io::writeObjGridMesh((dir / name).string(), depth.cview(), x_mm.cview(), y_mm.cview(), 10.0f);
        status = mesh ? Status::ok() : mesh.status();
      }
    }
    if (!status.isOk()) return reportFailure("export", status);
    ++written;
  }
  if (written == 0) return reportFailure("export", badInput("no depth frames in the recording (or in --range)"));
  std::printf("exported %llu depth frames as %s to %s\n", static_cast<unsigned long long>(written), format->c_str(),
              output->c_str());
  return 0;
}

int runInfo(int argc, char** argv) {
  ArgParser p(
      "info", "FILE [--json]",
      "What a Fringe recording (MCAP) holds: whether it was closed cleanly, duration, frames per\n"
      "channel, gaps and drops by reason, the stop reason, attachments and metadata. Reads the\n"
      "index when the file has one, else scans it (and says so).");
  p.flag("json", "print one JSON object");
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
    j["calibration"] = {{"camera", {{"width", rig->camera.width}, {"height", rig->camera.height}, {"fx", rig->camera.fx}, {"fy", rig->camera.fy}}},
                        {"projector", {{"width", rig->projector.width}, {"height", rig->projector.height}, {"fx", rig->projector.fx}, {"fy", rig->projector.fy}}},
                        {"baseline_mm", rig->T.norm()}};
  }
  nlohmann::json attachments = nlohmann::json::array();
  for (const auto& [name, data] : c.attachments)
    attachments.push_back({{"name", name}, {"bytes", data.size()}});
  j["attachments"] = attachments;
  for (const auto& [name, values] : c.metadata) j["metadata"][name] = values;
  if (!c.report.stopped_because.empty() && !c.report.used_index)
    j["scan_stopped"] = c.report.stopped_because;
  if (p.has("json")) {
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
    std::printf("  calibration: camera %dx%d f %.1f px, projector %dx%d f %.1f px, baseline %.1f mm\n",
                rig->camera.width, rig->camera.height, rig->camera.fx, rig->projector.width,
                rig->projector.height, rig->projector.fx, rig->T.norm());
  }
  for (const auto& [name, data] : c.attachments)
    std::printf("  attachment %s (%zu bytes)\n", name.c_str(), data.size());
  if (j.contains("scan_stopped"))
    std::printf("  scan stopped: %s\n", j["scan_stopped"].get<std::string>().c_str());
  return 0;
}

int runRecover(int argc, char** argv) {
  ArgParser p(
      "recover", "FILE [-o OUT]",
      "Rebuilds a recording that was not closed (crash, kill -9, power loss, full disk): scans it\n"
      "from the start, keeps every chunk whose CRC checks, and writes OUT with a fresh index and\n"
      "summary. Reports what was kept and what was lost. The input is never modified.");
  p.option("output", "OUT", "the rebuilt file", "FILE with .recovered.mcap");
  p.alias('o', "output");
  if (const auto code = parseCommandLine(p, "recover", argc, argv, true)) return *code;
  if (p.positionals().size() != 1)
    return reportFailure("recover", invalidArgument("give one recording file"));
  const std::string path = p.positionals()[0];
  std::string out = p.get("output").value_or("");
  if (out.empty()) out = std::filesystem::path(path).replace_extension(".recovered.mcap").string();
  auto contents = io::mcap::read(path, io::mcap::ReadMode::kLinear);
  if (!contents) return reportFailure("recover", contents.status());
  const auto& c = *contents;
  io::mcap::WriterOptions options;
  options.library =
      c.library.empty() ? "fringe 0.1.0 (recovered)" : c.library + " (recovered by fringe)";
  options.preallocate = false;
  auto writer = io::mcap::Writer::create(out, options);
  if (!writer) return reportFailure("recover", writer.status());
  std::map<uint16_t, uint16_t> schema_ids, channel_ids;
  for (const auto& [id, s] : c.schemas)
    schema_ids[id] = (*writer)->addSchema(s.name, s.encoding, s.data);
  for (const auto& [id, ch] : c.channels) {
    const auto it = schema_ids.find(ch.schema_id);
    channel_ids[id] = (*writer)->addChannel(ch.topic, ch.message_encoding,
                                            it == schema_ids.end() ? 0 : it->second, ch.metadata);
  }
  for (const auto& [name, values] : c.metadata) {
    if (Status s = (*writer)->addMetadata(name, values); !s.isOk())
      return reportFailure("recover", s);
  }
  for (const auto& [name, data] : c.attachments) {
    if (Status s = (*writer)->addAttachment(name, "application/octet-stream", 0, data); !s.isOk()) {
      return reportFailure("recover", s);
    }
  }
  // One chunk per frame time, as the recorder wrote them.
  uint64_t last_time = 0;
  bool any = false;
  for (const auto& m : c.messages) {
    const auto it = channel_ids.find(m.channel);
    if (it == channel_ids.end()) continue;
    if (any && m.log_time != last_time) {
      if (Status s = (*writer)->flushChunk(); !s.isOk()) return reportFailure("recover", s);
    }
    (*writer)->addMessage(it->second, m.sequence, m.log_time, m.publish_time, m.data.data(),
                          m.data.size());
    last_time = m.log_time;
    any = true;
  }
  if (Status s = (*writer)->close(); !s.isOk()) return reportFailure("recover", s);
  const Summary s = summarise(c);
  const uint64_t depth = s.per_topic.count("/fringe/depth") ? s.per_topic.at("/fringe/depth") : 0;
  std::printf("recovered %llu depth frames (%llu chunks) from %s -> %s\n",
              static_cast<unsigned long long>(depth),
              static_cast<unsigned long long>(c.report.chunks_ok), path.c_str(), out.c_str());
  if (c.report.chunks_bad_crc) {
    std::printf("lost: %llu chunks that failed their CRC\n",
                static_cast<unsigned long long>(c.report.chunks_bad_crc));
  }
  if (c.report.bytes_readable < c.report.bytes_total) {
    std::printf("lost: the last %llu bytes (%s)\n",
                static_cast<unsigned long long>(c.report.bytes_total - c.report.bytes_readable),
                c.report.stopped_because.c_str());
  } else if (!c.report.stopped_because.empty()) {
    std::printf("note: %s\n", c.report.stopped_because.c_str());
  }
  return 0;
}

}  // namespace fringe::tools
