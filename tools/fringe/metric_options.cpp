// What the calibrated commands share (`fringe simulate`, `decode --calib`, `patterns --method`):
// the pattern-set options, the calibration and scene options, writing a pattern set.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "args.h"
#include "commands.h"
#include "fringe/capture/virtual_rig.h"
#include "fringe/core/clock.h"
#include "fringe/decode/metric_decoder.h"
#include "fringe/io/atomic_file.h"
#include "fringe/io/calibration_file.h"
#include "fringe/io/writers.h"

namespace fringe::tools {

namespace {

Result<std::vector<double>> parsePeriods(const std::string& text) {
  std::vector<double> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || end != item.c_str() + item.size() || !std::isfinite(v)) {
      return invalidArgument("--periods: '" + item + "' is not a number");
    }
    out.push_back(v);
  }
  return out;
}

}  // namespace

void addPatternSetOptions(ArgParser& p, decode::PatternSetSpec& spec,
                          bool with_period_and_orientation) {
  // The command line's set is Gray code unless told otherwise (the library's is geometric).
  spec.method = decode::AbsoluteMethod::kGrayCode;
  p.bindChoice<decode::AbsoluteMethod>(
      "method", spec.method,
      {{"geometric", decode::AbsoluteMethod::kGeometric},
       {"graycode", decode::AbsoluteMethod::kGrayCode},
       {"multifrequency", decode::AbsoluteMethod::kMultiFrequency},
       {"marker", decode::AbsoluteMethod::kMarker}},
      "absolute phase: geometric constraint (3 frames), phase + complementary Gray code,\n"
      "hierarchical multi-frequency, or spatial unwrapping + an embedded marker stripe (3 frames)");
  if (with_period_and_orientation) {
    p.bind("period", spec.period, "PIXELS", "finest fringe period, projector pixels");
    p.bindChoice<decode::FringeOrientation>(
        "orientation", spec.orientation,
        {{"vertical", decode::FringeOrientation::kVertical},
         {"horizontal", decode::FringeOrientation::kHorizontal}},
        "fringe orientation (vertical stripes code columns)");
  }
  p.bindWith("periods", "P1,P2,...",
             "multi-frequency periods, coarsest first (the first >= the pattern extent)",
             "1.1 x extent, geometric mean, --period", [&spec](const std::string& text) {
               auto periods = parsePeriods(text);
               if (!periods) return periods.status();
               spec.periods = *periods;
               return Status::ok();
             });
  p.bindFlag("no-gray-inverse", spec.gray_inverse,
             "Gray code without inverse frames (thresholded at the phase frames' mean)", false);
}

decode::PatternSetSpec patternSetFrom(const ArgParser& p, decode::PatternSetSpec spec) {
  // --periods makes the set multi-frequency whatever --method says, in any order, and its
  // last period is the finest.
  if (p.has("periods")) {
    spec.method = decode::AbsoluteMethod::kMultiFrequency;
    if (!spec.periods.empty()) spec.period = spec.periods.back();
  }
  return spec;
}

Status writePatternSet(const decode::PatternSetSpec& spec, const std::string& dir, int bit_depth) {
  auto frames = decode::generatePatternSet(spec);
  if (!frames) return frames.status();
  FRINGE_RETURN_IF_ERROR(io::prepareOutputDirectory(dir));
  for (int i = 0; i < int(frames->size()); ++i) {
    char name[96];
    std::snprintf(name, sizeof(name), "%02d-%s.png", i + 1, spec.frameName(i).c_str());
    const std::string path = (std::filesystem::path(dir) / name).string();
    const Image<float>& unit = (*frames)[std::size_t(i)];
    if (bit_depth == 8) {
      const Image<uint8_t> q = decode::quantizePattern(unit);
      FRINGE_RETURN_IF_ERROR(io::writePng8(path, q.cview(), q.width(), 1));
    } else {
      Image<uint16_t> q(unit.width(), unit.height());
      for (std::size_t k = 0; k < unit.pixelCount(); ++k) {
        q.data()[k] = uint16_t(std::lround(std::clamp(unit.data()[k], 0.0f, 1.0f) * 65535.0f));
      }
      FRINGE_RETURN_IF_ERROR(io::writePng16(path, q.cview()));
    }
  }
  std::string precompensation;
  if (!spec.precompensation.isLinear()) {
    char text[96];
    if (spec.precompensation.levels.empty())
      std::snprintf(text, sizeof(text), ", pre-compensated for gamma %g",
                    spec.precompensation.gamma);
    else
      std::snprintf(text, sizeof(text), ", pre-compensated for the measured response (gamma %.3f)",
                    spec.precompensation.gamma);
    precompensation = text;
  }
  std::printf("wrote %d %s patterns (%dx%d, period %g px, %s fringes%s) to %s\n",
              int(frames->size()), decode::toString(spec.method), spec.projector_width,
              spec.projector_height, spec.period, decode::toString(spec.orientation),
              precompensation.c_str(), dir.c_str());
  return Status::ok();
}

Result<decode::RigCalibration> calibrationFrom(const ArgParser& p) {
  if (!p.has("calib")) return decode::defaultVirtualRig();
  return io::readCalibration(*p.get("calib"));
}

Result<capture::SceneSpec> sceneFrom(const ArgParser& p) {
  if (!p.has("scene")) return capture::defaultScene();
  std::string text = *p.get("scene");
  std::error_code ec;
  if (std::filesystem::is_regular_file(text, ec)) {
    std::ifstream in(text);
    std::stringstream ss;
    ss << in.rdbuf();
    if (!in.good() && !in.eof()) return notFound("cannot read scene file " + text);
    text = ss.str();
  }
  return capture::parseSceneSpec(text);
}

}  // namespace fringe::tools
