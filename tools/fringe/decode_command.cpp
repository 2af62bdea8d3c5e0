// `fringe decode`: three fringe images in, point cloud, mesh, depth and phase maps out.
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "args.h"
#include "commands.h"
#include "fringe/core/clock.h"
#include "fringe/decode/simd.h"
#include "fringe/io/atomic_file.h"
#include "fringe/io/calibration_file.h"
#include "fringe/io/writers.h"

namespace fringe::tools {
namespace {

// Everything `fringe decode` is told. The uncalibrated decoder's options are bound to
// `uncalibrated` (their ranges are DecodeOptions::check()'s), the calibrated ones to
// `calibrated` (MetricDecodeOptions::check()'s), which takes its noise threshold and
// orientation from `uncalibrated`.
struct DecodeCommandOptions {
  std::string output;
  std::string formats = "ply,obj,exr,png";
  bool ascii = false;
  std::optional<double> mesh_max_step;  // depth units; unset: zscale/4, or 10 mm calibrated
  decode::DecodeOptions uncalibrated;
  decode::MetricDecodeOptions calibrated;
  std::string response = "table";  // table|precompensated|none

  // The outputs' problems; each decoder's own are its options' check().
  std::vector<std::string> checkOutputs() const {
    std::vector<std::string> problems;
    if (mesh_max_step && !(*mesh_max_step >= 0.0 && *mesh_max_step <= 1e12))
      problems.push_back("the mesh's largest depth step must be 0..1e12 depth units");
    return problems;
  }
};

// A number for bindWith: all of `text`, finite (as the bound numbers are read).
Status parseNumber(const std::string& name, const std::string& text, double& value) {
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, value);
  if (text.empty() || r.ec != std::errc() || r.ptr != end || !std::isfinite(value))
    return invalidArgument("--" + name + " must be a number, got '" + text + "'");
  return Status::ok();
}

ArgParser makeDecodeParser(DecodeCommandOptions& c) {
  ArgParser p("decode", "IMG1 IMG2 IMG3 -o DIR [options]",
              "Decodes three phase-shifted fringe images (shifts of 2pi/3, in either direction and any\n"
              "rotation of the three) into a point cloud, mesh, depth map and phase map. Colour\n"
              "images are converted to luma; 16-bit images keep their precision. Uncalibrated depth\n"
              "uses the seed's model: depth = (phase_cycles - plane_phase) * zscale, with\n"
              "plane_phase = 0.5 - (c - N/2) / zskew along the fringe axis.");
  decode::DecodeOptions& o = c.uncalibrated;
  p.bind("output", c.output, "DIR", "output folder (created if missing)");
  p.alias('o', "output");
  p.bind("noise-threshold", o.noise_threshold, "N",
         "minimum fringe amplitude, 8-bit grey levels (0-255); darker pixels are masked");
  p.bind("zscale", o.zscale, "S", "depth units per fringe period of phase (seed model)");
  p.bind("zskew", o.zskew, "K", "reference plane skew, pixels per period; 0 disables it (seed model)");
  p.bindChoice<std::optional<decode::FringeOrientation>>(
      "orientation", o.orientation,
      {{"auto", std::nullopt},
       {"vertical", decode::FringeOrientation::kVertical},
       {"horizontal", decode::FringeOrientation::kHorizontal}},
      "fringe orientation: vertical stripes vary along x");
  p.bindChoice<std::optional<decode::ShiftDirection>>(
      "shift", o.direction,
      {{"auto", std::nullopt},
       {"forward", decode::ShiftDirection::kForward},
       {"reverse", decode::ShiftDirection::kReverse}},
      "phase-shift direction of the three frames");
  p.bindChoice<decode::UnwrapMode>(
      "unwrap", o.unwrap.mode,
      {{"quality", decode::UnwrapMode::kQuality}, {"fast", decode::UnwrapMode::kFast}},
      "spatial unwrapping: quality-guided, or scan-line span fill");
  p.bind("levels", o.unwrap.levels, "N", "quality bands for quality-guided unwrapping (2-16)");
  p.bind("min-region", o.unwrap.min_region_pixels, "PIXELS",
         "drop connected regions smaller than this (1 keeps all)");
  p.bind("erode", o.erode_pixels, "PIXELS", "erode ragged mask edges by this radius (0-16)");
  p.bindWith("saturation", "LEVEL", "sample level (native units) counted as saturated",
             "255, or the 16-bit maximum", [&o](const std::string& text) {
               double level = 0.0;
               FRINGE_RETURN_IF_ERROR(parseNumber("saturation", text, level));
               o.saturation_level = float(level);
               return Status::ok();
             });
  p.bind("formats", c.formats, "LIST",
         "outputs: any of ply,obj,exr,png (report.json is always written)");
  p.bindWith("mesh-max-step", "D", "largest depth step a mesh triangle may span, depth units",
             "zscale/4", [&c](const std::string& text) {
               double step = 0.0;
               FRINGE_RETURN_IF_ERROR(parseNumber("mesh-max-step", text, step));
               c.mesh_max_step = step;
               return Status::ok();
             });
  p.bindFlag("ascii", c.ascii, "write cloud.ply as ASCII instead of binary little-endian");
  p.option("calib", "FILE", "rig calibration (OpenCV YAML): metric decoding of a whole pattern set; the\n"
           "images are the set's frames in projection order (see fringe patterns --method)");
  decode::MetricDecodeOptions& m = c.calibrated;
  addPatternSetOptions(p, m.patterns, false);
  p.bind("period", m.patterns.period, "PIXELS",
         "with --calib: finest fringe period, projector pixels");
  p.bind("z-min", m.z_min, "MM",
         "with --calib: nearest depth kept (and the geometric method's reference)");
  p.bind("z-max", m.z_max, "MM", "with --calib: farthest depth kept");
  p.bindChoice<std::string>(
      "response", c.response,
      {{"table", "table"}, {"precompensated", "precompensated"}, {"none", "none"}},
      "with --calib: undo the calibration's projector response (fringe calibrate response) with a\n"
      "phase-error table; or the frames show patterns pre-compensated for it (fringe patterns\n"
      "--precompensate); or ignore it");
  p.bindWith("response-blur", "auto|PX",
             "with --response table: the blur (Gaussian sigma, projector pixels) that weakens the\n"
             "harmonics the response adds before the camera sees them; auto measures it on the\n"
             "captures' own phase, 0 assumes none (the curve alone)",
             "auto", [&m](const std::string& text) {
               if (text == "auto") {
                 m.response_blur_px = -1.0;
                 return Status::ok();
               }
               double px = 0.0;
               FRINGE_RETURN_IF_ERROR(parseNumber("response-blur", text, px));
               if (!(px >= 0.0 && px <= 50.0))
                 return invalidArgument("--response-blur takes auto or 0..50 projector pixels (got " + text + ")");
               m.response_blur_px = px;
               return Status::ok();
             });
  return p;
}

// --formats, --ascii and --mesh-max-step, shared by the uncalibrated and calibrated paths.
Result<OutputSelection> outputSelectionFrom(const DecodeCommandOptions& c) {
  auto selection = parseFormats(c.formats);
  if (!selection) return selection.status();
  selection->ascii_ply = c.ascii;
  if (c.mesh_max_step) selection->mesh_max_step = *c.mesh_max_step;
  return selection;
}

nlohmann::json timingsJson(const decode::DecodeTimings& t, double load_ms, double write_ms) {
  return {{"load", load_ms},        {"wrap", t.wrap_ms},   {"analyse", t.analyse_ms},
          {"quality", t.quality_ms}, {"unwrap", t.unwrap_ms}, {"depth_and_cloud", t.depth_ms},
          {"decode_total", t.total_ms}, {"write", write_ms}};
}

}  // namespace

int reportFailure(const std::string& command, const Status& status) {
  std::fprintf(stderr, "fringe %s: %s\n", command.c_str(), status.message().c_str());
  return exitCodeFor(status.code());
}

std::optional<int> parseCommandLine(ArgParser& parser, const std::string& command, int argc,
                                    char** argv, bool takes_positionals) {
  const Status status = parser.parse(argc, argv);
  if (!status.isOk()) {
    return reportFailure(command, invalidArgument(status.message() + " (see fringe " + command + " --help)"));
  }
  if (parser.helpRequested()) {
    std::fputs(parser.help().c_str(), stdout);
    return 0;
  }
  if (!takes_positionals && !parser.positionals().empty()) {
    return reportFailure(command, invalidArgument("unexpected argument '" + parser.positionals()[0] + "'"));
  }
  return std::nullopt;
}

Result<OutputSelection> parseFormats(const std::string& list) {
  OutputSelection s;
  s.ply = s.obj = s.exr = s.png = false;
  std::stringstream in(list);
  std::string item;
  bool any = false;
  while (std::getline(in, item, ',')) {
    if (item == "ply") s.ply = true;
    else if (item == "obj") s.obj = true;
    else if (item == "exr") s.exr = true;
    else if (item == "png") s.png = true;
    else return invalidArgument("--formats: unknown format '" + item + "' (expected ply, obj, exr, png)");
    any = true;
  }
  if (!any) return invalidArgument("--formats needs at least one of ply, obj, exr, png");
  return s;
}

Status decodeAndWrite(const DecodeJob& job, const std::array<io::LoadedImage, 3>& frames) {
  for (int i = 1; i < 3; ++i) {
    const auto& f = frames[std::size_t(i)];
    if (f.width != frames[0].width || f.height != frames[0].height) {
      return badInput("image " + std::to_string(i + 1) + " (" + job.inputs[std::size_t(i)] + ") is " +
                      std::to_string(f.width) + "x" + std::to_string(f.height) + " but image 1 is " +
                      std::to_string(frames[0].width) + "x" + std::to_string(frames[0].height));
    }
    if (f.bit_depth != frames[0].bit_depth) {
      return badInput("image " + std::to_string(i + 1) + " is " + std::to_string(f.bit_depth) +
                      "-bit but image 1 is " + std::to_string(frames[0].bit_depth) + "-bit");
    }
  }
  // The cloud's colour: per channel the brightest of the three frames (the seed's "lightest"
  // blend), which shows the surface as if fully lit.
  Image<uint8_t> rgb;
  const bool colour = frames[0].colour && frames[1].colour && frames[2].colour;
  if (colour) {
    rgb.reset(frames[0].width * 3, frames[0].height);
    for (int y = 0; y < rgb.height(); ++y) {
      const uint8_t* a = frames[0].rgb.row(y);
      const uint8_t* b = frames[1].rgb.row(y);
      const uint8_t* c = frames[2].rgb.row(y);
      uint8_t* o = rgb.row(y);
      for (int x = 0; x < rgb.width(); ++x) o[x] = std::max(a[x], std::max(b[x], c[x]));
    }
  }

  decode::ThreePhaseDecoder decoder(job.options);
  Status status;
  if (frames[0].bit_depth == 8) {
    status = decoder.decode({frames[0].luma8.cview(), frames[1].luma8.cview(), frames[2].luma8.cview()},
                            colour ? rgb.data() : nullptr);
  } else {
    status = decoder.decode({frames[0].luma16.cview(), frames[1].luma16.cview(), frames[2].luma16.cview()},
                            16, colour ? rgb.data() : nullptr);
  }
  if (!status.isOk()) return status;
  const decode::DecodeResult& r = decoder.result();

  FRINGE_RETURN_IF_ERROR(io::prepareOutputDirectory(job.output_dir));
  const std::filesystem::path dir(job.output_dir);
  auto path = [&](const char* name) { return (dir / name).string(); };
  Stopwatch write_timer;
  nlohmann::json outputs = nlohmann::json::object();
  const double mesh_step = job.outputs.mesh_max_step >= 0.0 ? job.outputs.mesh_max_step
                                                             : 0.25 * std::fabs(job.options.zscale);
  if (job.outputs.ply) {
    FRINGE_RETURN_IF_ERROR(io::writePly(path("cloud.ply"), r.cloud_storage.data(), r.cloud_size,
                                        job.outputs.ascii_ply));
    outputs["cloud.ply"] = {{"points", r.cloud_size}, {"format", job.outputs.ascii_ply ? "ascii" : "binary_little_endian"}};
  }
  if (job.outputs.obj) {
    auto mesh = io::writeObjGridMesh(path("mesh.obj"), r.depth.cview(), float(mesh_step),
                                     job.outputs.png ? "texture.png" : "");
    if (!mesh) return mesh.status();
    outputs["mesh.obj"] = {{"vertices", mesh->vertices}, {"triangles", mesh->triangles},
                           {"dropped_at_discontinuities", mesh->dropped_triangles},
                           {"max_depth_step", mesh_step}};
  }
  if (job.outputs.exr) {
    // confidence: fringe amplitude as a fraction of half the 8-bit range, 0 where no depth.
    Image<float> confidence(r.width, r.height);
    Image<float> luminance(r.width, r.height);
    for (int y = 0; y < r.height; ++y) {
      for (int x = 0; x < r.width; ++x) {
        const bool ok = r.state.at(x, y) == decode::pixel_state::kUnwrapped;
        confidence.at(x, y) = ok ? std::min(1.0f, r.modulation.at(x, y) / 127.5f) : 0.0f;
        luminance.at(x, y) = float(r.texture.at(x, y)) / 255.0f;
      }
    }
    FRINGE_RETURN_IF_ERROR(io::writeExr(path("depth.exr"), {{"Z", r.depth.cview()},
                                                            {"confidence", confidence.cview()},
                                                            {"Y", luminance.cview()}}));
    FRINGE_RETURN_IF_ERROR(io::writeExr(path("phase.exr"), {{"phase", r.unwrapped.cview()}}));
    outputs["depth.exr"] = {{"channels", {"Z", "confidence", "Y"}}, {"no_data", "NaN"}};
    outputs["phase.exr"] = {{"channels", {"phase"}}, {"unit", "radians"}, {"no_data", "NaN"}};
  }
  nlohmann::json depth_png;
  if (job.outputs.png) {
    auto enc = io::writeDepthPng16(path("depth.png"), r.depth.cview(), "zscale units (uncalibrated)");
    if (!enc) return enc.status();
    depth_png = {{"offset", enc->offset}, {"scale", enc->scale}, {"unit", enc->unit},
                 {"formula", "depth = offset + (code - 1) / scale; code 0 = no data"}};
    outputs["depth.png"] = depth_png;
    if (colour) {
      FRINGE_RETURN_IF_ERROR(io::writePng8(path("texture.png"), rgb.cview(), r.width, 3));
    } else {
      FRINGE_RETURN_IF_ERROR(io::writePng8(path("texture.png"), r.texture.cview(), r.width, 1));
    }
    outputs["texture.png"] = {{"channels", colour ? 3 : 1}};
    // A picture to look at: depth shaded near (bright) to far (dark) over 2nd..98th
    // percentile, no data black. For eyes only; depth.png/depth.exr carry the numbers.
    std::vector<float> finite;
    finite.reserve(r.cloud_size);
    for (std::size_t i = 0; i < r.depth.pixelCount(); ++i) {
      if (std::isfinite(r.depth.data()[i])) finite.push_back(r.depth.data()[i]);
    }
    std::sort(finite.begin(), finite.end());
    const float lo = finite[finite.size() / 50];
    const float hi = finite[finite.size() - 1 - finite.size() / 50];
    Image<uint8_t> preview(r.width * 3, r.height);
    for (int y = 0; y < r.height; ++y) {
      for (int x = 0; x < r.width; ++x) {
        const float d = r.depth.at(x, y);
        uint8_t* p = preview.row(y) + 3 * x;
        if (!std::isfinite(d)) {
          p[0] = p[1] = p[2] = 0;
          continue;
        }
        const float t = hi > lo ? std::clamp((d - lo) / (hi - lo), 0.0f, 1.0f) : 0.5f;
        p[0] = uint8_t(40 + 215 * t);                          // warm where the depth value is high
        p[1] = uint8_t(40 + 200 * (1.0f - std::fabs(2.0f * t - 1.0f)));
        p[2] = uint8_t(40 + 215 * (1.0f - t));
      }
    }
    FRINGE_RETURN_IF_ERROR(io::writePng8(path("depth-preview.png"), preview.cview(), r.width, 3));
    outputs["depth-preview.png"] = {{"range", {lo, hi}}, {"note", "for viewing only"}};
  }
  const double write_ms = write_timer.elapsedMs();

  const uint64_t total = uint64_t(r.width) * uint64_t(r.height);
  const auto& u = r.unwrap_stats;
  nlohmann::json regions = nlohmann::json::array();
  int removed_regions = 0;
  for (const auto& region : u.regions) {
    if (!region.kept) {
      ++removed_regions;
      continue;
    }
    if (regions.size() < 100) {
      regions.push_back({{"seed_x", region.seed_x}, {"seed_y", region.seed_y}, {"pixels", region.pixels}});
    }
  }
  const double inconsistency = decode::unwrapInconsistency(r.unwrapped.cview(), r.state.cview());
  nlohmann::json report = {
      {"fringe_version", "0.1.0"},
      {"command", "decode"},
      {"inputs", job.inputs},
      {"image", {{"width", r.width}, {"height", r.height}, {"bit_depth", frames[0].bit_depth}, {"colour", colour}}},
      {"parameters",
       {{"noise_threshold", job.options.noise_threshold},
        {"zscale", job.options.zscale},
        {"zskew", job.options.zskew},
        {"orientation", job.options.orientation ? decode::toString(*job.options.orientation) : "auto"},
        {"shift", job.options.direction ? decode::toString(*job.options.direction) : "auto"},
        {"unwrap", decode::toString(job.options.unwrap.mode)},
        {"levels", job.options.unwrap.levels},
        {"min_region", job.options.unwrap.min_region_pixels},
        {"erode", job.options.erode_pixels},
        {"saturation", job.options.saturation_level ? nlohmann::json(*job.options.saturation_level) : nlohmann::json("max code")}}},
      {"orientation", {{"value", decode::toString(r.orientation)}, {"detected", r.orientation_detected}}},
      {"shift_direction", {{"value", decode::toString(r.direction)}, {"detected", r.direction_detected}}},
      {"pixels",
       {{"total", total},
        {"valid", r.cloud_size},
        {"dark", r.wrap_stats.dark},
        {"saturated", r.wrap_stats.saturated},
        {"removed_small_regions_or_eroded", total - r.cloud_size - r.wrap_stats.dark - r.wrap_stats.saturated}}},
      {"valid_fraction", double(r.cloud_size) / double(total)},
      {"regions", {{"count", u.regions_kept}, {"removed_small", removed_regions}, {"list", regions}}},
      {"unwrap_inconsistency", inconsistency},
      {"depth_unit", "zscale units (uncalibrated seed model)"},
      {"simd_target", decode::activeSimdTarget()},
      {"timings_ms", timingsJson(r.timings, job.load_ms, write_ms)},
      {"outputs", outputs}};
  FRINGE_RETURN_IF_ERROR(io::writeFileAtomically(path("report.json"), report.dump(2) + "\n"));

  std::printf("decoded %dx%d: %zu valid points (%.1f%%), %d region%s, %s fringes, %s shift, "
              "decode %.2f ms -> %s\n",
              r.width, r.height, r.cloud_size, 100.0 * double(r.cloud_size) / double(total),
              u.regions_kept, u.regions_kept == 1 ? "" : "s", decode::toString(r.orientation),
              decode::toString(r.direction), r.timings.total_ms, job.output_dir.c_str());
  return Status::ok();
}

int runDecode(int argc, char** argv) {
  DecodeCommandOptions options;  // the parser writes every option here
  ArgParser parser = makeDecodeParser(options);
  if (const auto code = parseCommandLine(parser, "decode", argc, argv, true)) return *code;
  const auto& files = parser.positionals();
  if (parser.has("calib")) {
    if (options.output.empty())
      return reportFailure("decode", invalidArgument("missing -o DIR (the output folder)"));
    if (files.empty()) return reportFailure("decode", invalidArgument("no images given (see fringe decode --help)"));
    auto selection = outputSelectionFrom(options);
    if (!selection) return reportFailure("decode", selection.status());
    const std::string calib = *parser.get("calib");
    auto rig = io::readCalibration(calib);
    if (!rig) return reportFailure("decode", rig.status());
    decode::MetricDecodeOptions metric = options.calibrated;
    metric.patterns = patternSetFrom(parser, metric.patterns);
    metric.patterns.orientation =
        options.uncalibrated.orientation.value_or(decode::FringeOrientation::kVertical);
    metric.patterns.projector_width = rig->projector.width;
    metric.patterns.projector_height = rig->projector.height;
    metric.noise_threshold = options.uncalibrated.noise_threshold;
    metric.correct_response = options.response != "none";
    if (options.response == "precompensated") metric.patterns.precompensation = rig->response;
    auto problems = metric.check();
    for (auto& p : options.checkOutputs()) problems.push_back(p);
    if (!problems.empty()) return reportFailure("decode", invalidArgument(joinProblems(problems)));
    const Status status = metricDecodeAndWrite(calib, *rig, metric, options.response, files,
                                               options.output, *selection);
    if (!status.isOk()) return reportFailure("decode", status);
    return 0;
  }
  if (files.size() != 3) {
    return reportFailure("decode", invalidArgument("expected exactly 3 images, got " +
                                                   std::to_string(files.size()) +
                                                   " (see fringe decode --help)"));
  }
  if (options.output.empty()) {
    return reportFailure("decode", invalidArgument("missing -o DIR (the output folder)"));
  }
  auto problems = options.uncalibrated.check();
  for (auto& p : options.checkOutputs()) problems.push_back(p);
  if (!problems.empty()) return reportFailure("decode", invalidArgument(joinProblems(problems)));
  auto formats = outputSelectionFrom(options);
  if (!formats) return reportFailure("decode", formats.status());

  DecodeJob job;
  job.inputs = files;
  job.output_dir = options.output;
  job.options = options.uncalibrated;
  job.outputs = *formats;
  Stopwatch load_timer;
  std::array<io::LoadedImage, 3> frames;
  for (std::size_t i = 0; i < 3; ++i) {
    auto image = io::loadImage(files[i]);
    if (!image) return reportFailure("decode", image.status());
    frames[i] = std::move(image.value());
  }
  job.load_ms = load_timer.elapsedMs();
  const Status status = decodeAndWrite(job, frames);
  if (!status.isOk()) return reportFailure("decode", status);
  return 0;
}

}  // namespace fringe::tools
