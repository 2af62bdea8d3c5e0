// `fringe calibrate`: measurements that go into the rig calibration file: the projector
// response (here), the latency (calibrate_latency.cpp) and the geometry (calibrate_geometry.cpp).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "args.h"
#include "command_table.h"
#include "commands.h"
#include "fringe/capture/virtual_rig.h"
#include "fringe/decode/response.h"
#include "fringe/io/atomic_file.h"
#include "fringe/io/calibration_file.h"
#include "fringe/io/writers.h"
#include "calibrate_geometry.h"

namespace fringe::tools {
namespace {

void levelName(char* buffer, std::size_t size, int code) {
  std::snprintf(buffer, size, "level-%03d.png", code);
}

// level-NNN.png captures in `dir`, NNN the 8-bit grey level the projector showed.
Status readCaptures(const std::string& dir, std::vector<double>& levels,
                    std::vector<io::LoadedImage>& images) {
  std::error_code ec;
  std::vector<std::pair<int, std::filesystem::path>> found;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const std::string file = entry.path().filename().string();
    // level-NNN.png exactly: three digits.
    if (file.size() == 13 && file.rfind("level-", 0) == 0 && file.compare(9, 4, ".png") == 0 &&
        std::isdigit(static_cast<unsigned char>(file[6])) &&
        std::isdigit(static_cast<unsigned char>(file[7])) &&
        std::isdigit(static_cast<unsigned char>(file[8])))
      found.emplace_back(std::stoi(file.substr(6, 3)), entry.path());
  }
  if (ec) return notFound("cannot read capture folder " + dir + ": " + ec.message());
  std::sort(found.begin(), found.end());
  if (found.empty())
    return badInput("no level-NNN.png captures in " + dir +
                    " (write the patterns with --write-patterns)");
  if (found.front().first != 0 || found.back().first != 255) {
    return badInput("the captures in " + dir +
                    " must include level-000.png (black) and level-255.png (white)");
  }
  for (const auto& [code, path] : found) {
    if (code > 255) return badInput(path.string() + ": levels are 8-bit grey values, 000-255");
    auto image = io::loadImage(path.string());
    if (!image) return image.status();
    if (!images.empty() && (image->bit_depth != images[0].bit_depth ||
                            image->width != images[0].width || image->height != images[0].height)) {
      return badInput(path.string() + " is " + std::to_string(image->width) + "x" +
                      std::to_string(image->height) + " " + std::to_string(image->bit_depth) +
                      "-bit, unlike the first capture");
    }
    levels.push_back(code / 255.0);
    images.push_back(std::move(image.value()));
  }
  return Status::ok();
}

// What `fringe calibrate response` is told besides --calib and --scene. The virtual rig's
// ranges are the command line's (tighter than PhotometricOptions::check()'s, which the rig
// applies too); the fit's are ResponseFitOptions::check()'s.
struct ResponseOptions {
  std::string output;
  std::string captures;        // measure from these captures; "": the virtual rig
  std::string write_patterns;  // write the level patterns here and stop
  int levels = 17;
  decode::ResponseFitOptions fit;
  capture::PhotometricOptions photometric = virtualRigPhotometric();
  int seed = 1;  // into photometric.seed

  static capture::PhotometricOptions virtualRigPhotometric() {
    capture::PhotometricOptions ph;
    ph.projector_response.gamma = 2.2;  // a typical projector's, for the fit to find
    ph.exposure = 0.8;
    return ph;
  }
  // What the chosen source uses: the level patterns only their count, captures the fit too.
  std::vector<std::string> check() const {
    std::vector<std::string> problems;
    if (levels < 2 || levels > 256) problems.push_back("levels must be 2..256");
    if (!write_patterns.empty()) return problems;
    for (auto& p : fit.check()) problems.push_back(p);
    if (!captures.empty()) return problems;
    const double gamma = photometric.projector_response.gamma;
    if (!(gamma >= 0.1 && gamma <= 10.0)) problems.push_back("gamma must be 0.1..10");
    if (!(photometric.read_noise >= 0.0 && photometric.read_noise <= 100.0))
      problems.push_back("noise must be 0..100 grey levels");
    if (!(photometric.exposure >= 1e-3 && photometric.exposure <= 100.0))
      problems.push_back("exposure must be 0.001..100 (fraction of full scale)");
    if (seed < 0 || seed > (1 << 30)) problems.push_back("the seed must be 0..2^30");
    return problems;
  }
};

int runResponse(int argc, char** argv) {
  ArgParser p(
      "calibrate response", "-o FILE [options]",
      "Measures the projector-camera response: the projector shows uniform grey levels, the\n"
      "camera captures each, and the normalised response (I(p) - I(0)) / (I(1) - I(0)) is\n"
      "averaged over the lit pixels and fitted with p^gamma. The calibration (--calib, or the\n"
      "built-in rig) is written to FILE with the curve and gamma added. Sources:\n"
      "  --captures DIR   level-NNN.png captures (NNN = grey level shown, 000 and 255 required);\n"
      "                   --write-patterns DIR writes the projector images to show for them\n"
      "  (neither)        the virtual rig, whose projector has gamma --gamma, on --scene");
  ResponseOptions o;
  capture::PhotometricOptions& ph = o.photometric;
  p.bind("output", o.output, "FILE",
         "calibration file to write (the input calibration plus the response)");
  p.alias('o', "output");
  p.option("calib", "FILE", "rig calibration to add the response to", "built-in virtual rig");
  p.bind("captures", o.captures, "DIR", "measure from these captures instead of the virtual rig");
  p.bind("write-patterns", o.write_patterns, "DIR",
         "write the uniform level patterns (projector-sized) and stop");
  p.bind("levels", o.levels, "N", "uniform levels from black to white (2-256)");
  p.bind("min-contrast", o.fit.min_contrast, "N",
         "white minus black a pixel needs to count, 8-bit grey levels");
  p.option("scene", "SPEC|FILE", "virtual rig: the scene (see fringe simulate)", "built-in scene");
  p.bind("gamma", ph.projector_response.gamma, "G", "virtual rig: its projector's gamma");
  p.bind("noise", ph.read_noise, "SIGMA", "virtual rig: camera read noise, 8-bit grey levels");
  p.bind("exposure", ph.exposure, "E",
         "virtual rig: signal for albedo 1 under white at 1 m, fraction of full scale");
  p.bind("seed", o.seed, "N", "virtual rig: noise seed");
  if (const auto code = parseCommandLine(p, "calibrate response", argc, argv, false)) return *code;
  const char* command = "calibrate response";
  if (const auto problems = o.check(); !problems.empty())
    return reportFailure(command, invalidArgument(joinProblems(problems)));
  ph.seed = uint32_t(o.seed);
  auto rig = calibrationFrom(p);
  if (!rig) return reportFailure(command, rig.status());
  const std::vector<double> levels = decode::responseLevels(o.levels);

  if (!o.write_patterns.empty()) {
    const std::string& dir = o.write_patterns;
    Status status = io::prepareOutputDirectory(dir);
    if (!status.isOk()) return reportFailure(command, status);
    Image<uint8_t> pattern(rig->projector.width, rig->projector.height);
    for (double level : levels) {
      const int code = int(std::lround(level * 255.0));
      pattern.fill(uint8_t(code));
      char name[32];
      levelName(name, sizeof(name), code);
      status = io::writePng8((std::filesystem::path(dir) / name).string(), pattern.cview(),
                             pattern.width(), 1);
      if (!status.isOk()) return reportFailure(command, status);
    }
    std::printf(
        "wrote %zu uniform level patterns (%dx%d) to %s: show each, capture it as level-NNN.png, "
        "then run\n"
        "fringe calibrate response --captures DIR --calib FILE -o FILE\n",
        levels.size(), rig->projector.width, rig->projector.height, dir.c_str());
    return 0;
  }
  if (o.output.empty()) return reportFailure(command, invalidArgument("missing -o FILE"));

  Result<decode::ResponseFit> fit = invalidArgument("no measurement");
  std::string source;
  if (!o.captures.empty()) {
    std::vector<double> captured_levels;
    std::vector<io::LoadedImage> images;
    const Status status = readCaptures(o.captures, captured_levels, images);
    if (!status.isOk()) return reportFailure(command, status);
    if (const auto problems = rig->checkImageSize(images[0].width, images[0].height);
        !problems.empty()) {
      return reportFailure(command, badInput(problems.back()));
    }
    if (images[0].bit_depth == 8) {
      std::vector<ImageView<const uint8_t>> views;
      for (const auto& im : images) views.push_back(im.luma8.cview());
      fit = decode::fitResponse(captured_levels, views, o.fit);
    } else {
      std::vector<ImageView<const uint16_t>> views;
      for (const auto& im : images) views.push_back(im.luma16.cview());
      fit = decode::fitResponse(captured_levels, views, 16, o.fit);
    }
    source = std::to_string(images.size()) + " captures in " + o.captures;
  } else {
    auto scene = sceneFrom(p);
    if (!scene) return reportFailure(command, scene.status());
    auto made = capture::VirtualRig::create(*rig, *scene, ph);
    if (!made) return reportFailure(command, made.status());
    std::vector<Image<uint8_t>> frames;
    Image<float> pattern(rig->projector.width, rig->projector.height);
    for (double level : levels) {
      pattern.fill(float(level));
      frames.emplace_back(rig->camera.width, rig->camera.height);
      const Status s = (*made)->render(0, pattern.cview(), frames.back().view());
      if (!s.isOk()) return reportFailure(command, s);
    }
    std::vector<ImageView<const uint8_t>> views;
    for (const auto& f : frames) views.push_back(f.cview());
    fit = decode::fitResponse(levels, views, o.fit);
    char text[96];
    std::snprintf(text, sizeof(text), "the virtual rig (projector gamma %g)",
                  ph.projector_response.gamma);
    source = text;
  }
  if (!fit) return reportFailure(command, fit.status());
  decode::RigCalibration out = *rig;
  out.response = fit->model;
  const Status written = io::writeCalibration(o.output, out);
  if (!written.isOk()) return reportFailure(command, written);
  auto table = decode::PhaseCorrection::build(out.response, decode::ResponseModel{});
  std::printf(
      "measured the projector response from %s: %zu levels on %llu pixels, gamma %.3f (curve "
      "within %.1e "
      "of p^gamma)\n",
      source.c_str(), fit->model.levels.size(), static_cast<unsigned long long>(fit->pixels),
      fit->model.gamma, fit->gamma_rms);
  if (table) {
    std::printf(
        "uncorrected, it shifts the decoded phase by up to %.3f rad (%.2f px at a 20 px period); "
        "fringe decode --calib %s corrects it\n",
        table->maxError(), table->maxError() / (2.0 * 3.14159265358979323846) * 20.0,
        o.output.c_str());
  } else {
    std::printf("warning: %s\n", table.status().message().c_str());
  }
  std::printf("wrote %s\n", o.output.c_str());
  return 0;
}

}  // namespace

int runCalibrate(int argc, char** argv) {
  static const Command kMeasurements[] = {
      {"response",
       "the projector-camera response (gamma): uniform grey levels, fitted, stored in the "
       "calibration file for fringe decode --calib and fringe patterns --precompensate",
       runResponse},
      {"latency",
       "the display-to-camera latency for software sync (--sync-latency-ms), from black/white "
       "flashes seen by a free-running camera",
       runLatency},
      {"board", "the calibration board to print (checkerboard or ChArUco)", runCalibrateBoard},
      {"camera", "the camera's lens from board views (a folder, the virtual rig, or live)",
       runCalibrateCamera},
      {"projector",
       "the projector's lens and pose: local homographies of Gray-code + phase coordinates "
       "(Moreno & Taubin) or the inverse camera (the seed's method)",
       runCalibrateProjector},
      {"system", "camera, projector and pose at once, refined together", runCalibrateSystem},
      {"check", "scan the flat board with a calibration: flatness and scale error",
       runCalibrateCheck},
  };
  const CommandTable table{
      "fringe calibrate", "Usage: fringe calibrate <measurement> [options]\n\nMeasurements:\n",
      "\nOrder on a new rig: response (gamma) first, then system (or camera, then projector),\n"
      "then check. See the README's \"Calibrating a rig\".\n",
      "measurement", kMeasurements};
  return dispatch(table, argc, argv);
}

}  // namespace fringe::tools
