// `fringe export`: a recording's depth frames as EXR, 16-bit PNG, PLY or OBJ files.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "args.h"
#include "commands.h"
#include "fringe/io/atomic_file.h"
#include "fringe/io/calibration_file.h"
#include "fringe/io/mcap.h"
#include "fringe/io/recording.h"
#include "fringe/io/writers.h"

namespace fringe::tools {
namespace {

enum class ExportFormat { kExr, kPng16, kPly, kObj };

const std::vector<std::pair<std::string, ExportFormat>>& exportFormats() {
  static const std::vector<std::pair<std::string, ExportFormat>> formats = {
      {"exr", ExportFormat::kExr},
      {"png16", ExportFormat::kPng16},
      {"ply", ExportFormat::kPly},
      {"obj", ExportFormat::kObj}};
  return formats;
}

std::string formatName(ExportFormat format) {
  for (const auto& [name, value] : exportFormats()) {
    if (value == format) return name;
  }
  return "?";
}

// What `fringe export` writes, and where; check() says what is missing or inconsistent.
struct ExportOptions {
  ExportFormat format = ExportFormat::kExr;
  std::string output;  // the output folder (required)
  // Camera frame numbers kept, inclusive (--range FIRST:LAST; all of them without it).
  uint64_t first = 0, last = UINT64_MAX;
  std::vector<std::string> check() const {
    std::vector<std::string> problems;
    if (output.empty()) problems.push_back("missing -o DIR");
    if (last < first) problems.push_back("--range: LAST is before FIRST");
    return problems;
  }
};

}  // namespace

int runExport(int argc, char** argv) {
  ArgParser p(
      "export", "FILE --to exr|png16|ply|obj -o DIR [--range FIRST:LAST]",
      "Writes the depth frames of a recording as files other tools read: exr (Z in mm and\n"
      "confidence: Blender, Houdini, TouchDesigner, Nuke), png16 (depth in mm as 16-bit PNG with "
      "its\n"
      "scale in a text chunk), ply (point cloud in mm: MeshLab, CloudCompare, Open3D) or obj "
      "(grid\n"
      "mesh in mm). ply and obj use the calibration stored in the recording. Files are named by\n"
      "camera frame number; --range keeps camera frames FIRST..LAST.");
  ExportOptions o;
  p.bindChoice("to", o.format, exportFormats(), "output format");
  p.bind("output", o.output, "DIR", "output folder");
  p.alias('o', "output");
  p.bindWith("range", "FIRST:LAST", "camera frame numbers to export (inclusive)", "all",
             [&o](const std::string& text) {
               const auto colon = text.find(':');
               if (colon == std::string::npos) return invalidArgument("--range must be FIRST:LAST");
               char* end = nullptr;
               o.first = std::strtoull(text.substr(0, colon).c_str(), &end, 10);
               o.last = std::strtoull(text.substr(colon + 1).c_str(), &end, 10);
               return Status::ok();
             });
  if (const auto code = parseCommandLine(p, "export", argc, argv, true)) return *code;
  if (p.positionals().size() != 1)
    return reportFailure("export", invalidArgument("give one recording file"));
  if (auto problems = o.check(); !problems.empty())
    return reportFailure("export", invalidArgument(joinProblems(problems)));
  const uint64_t first = o.first, last = o.last;
  const std::string& output = o.output;
  const ExportFormat format = o.format;
  auto contents = io::mcap::read(p.positionals()[0]);
  if (!contents) return reportFailure("export", contents.status());
  std::map<uint16_t, std::string> topic;
  for (const auto& [id, ch] : contents->channels) topic[id] = ch.topic;
  // Geometry for ply/obj: the recording's own calibration.
  Image<float> ray_x, ray_y;
  if (format == ExportFormat::kPly || format == ExportFormat::kObj) {
    auto rig = io::recordingCalibration(*contents);
    if (!rig)
      return reportFailure("export",
                           badInput(rig.status().message() + "; export it as exr or png16"));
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
  if (Status s = io::prepareOutputDirectory(output); !s.isOk()) return reportFailure("export", s);
  uint64_t written = 0;
  Image<float> depth, confidence, x_mm, y_mm;
  std::vector<decode::CloudPoint> cloud;
  for (const auto& m : contents->messages) {
    if (topic[m.channel] != "/fringe/depth" || m.sequence < first || m.sequence > last) continue;
    io::ImageMessage image;
    if (!io::parseImage(m.data, image))
      return reportFailure("export", badInput("depth message of frame " +
                                              std::to_string(m.sequence) + " is not an Image"));
    if (Status s = io::depthMillimetres(image, contents->channels.at(m.channel), depth); !s.isOk())
      return reportFailure("export",
                           badInput("frame " + std::to_string(m.sequence) + ": " + s.message()));
    const int w = depth.width(), h = depth.height();
    char name[64];
    const std::filesystem::path dir(output);
    Status status;
    if (format == ExportFormat::kExr) {
      std::snprintf(name, sizeof(name), "depth-%08u.exr", m.sequence);
      status = io::writeExr((dir / name).string(), {{"Z", depth.cview()}});
    } else if (format == ExportFormat::kPng16) {
      std::snprintf(name, sizeof(name), "depth-%08u.png", m.sequence);
      auto enc = io::writeDepthPng16((dir / name).string(), depth.cview(), "mm");
      status = enc ? Status::ok() : enc.status();
    } else {
      if (ray_x.width() != w || ray_x.height() != h) {
        return reportFailure(
            "export", badInput("the recording's calibration does not match its " +
                               std::to_string(w) + "x" + std::to_string(h) + " depth frames"));
      }
      x_mm.reset(w, h);
      y_mm.reset(w, h);
      cloud.clear();
      for (std::size_t i = 0; i < depth.pixelCount(); ++i) {
        const float z = depth.data()[i];
        x_mm.data()[i] = z * ray_x.data()[i];
        y_mm.data()[i] = z * ray_y.data()[i];
        if (std::isfinite(z))
          cloud.push_back({x_mm.data()[i], y_mm.data()[i], z, 200, 200, 200, 0});
      }
      if (format == ExportFormat::kPly) {
        std::snprintf(name, sizeof(name), "cloud-%08u.ply", m.sequence);
        status = io::writePly((dir / name).string(), cloud.data(), cloud.size(), false);
      } else {
        std::snprintf(name, sizeof(name), "mesh-%08u.obj", m.sequence);
        auto mesh = io::writeObjGridMesh((dir / name).string(), depth.cview(), x_mm.cview(),
                                         y_mm.cview(), 10.0f);
        status = mesh ? Status::ok() : mesh.status();
      }
    }
    if (!status.isOk()) return reportFailure("export", status);
    ++written;
  }
  if (written == 0)
    return reportFailure("export", badInput("no depth frames in the recording (or in --range)"));
  std::printf("exported %llu depth frames as %s to %s\n", static_cast<unsigned long long>(written),
              formatName(format).c_str(), output.c_str());
  return 0;
}

}  // namespace fringe::tools
