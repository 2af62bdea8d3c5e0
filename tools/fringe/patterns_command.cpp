// `fringe patterns`: writes the three-phase patterns to project.
#include <cstdio>
#include <filesystem>

#include "args.h"
#include "commands.h"
#include "fringe/decode/patterns.h"
#include "fringe/io/atomic_file.h"
#include "fringe/io/calibration_file.h"
#include "fringe/io/writers.h"
#include "fringe/pipeline/pipeline.h"

namespace fringe::tools {

int runPatterns(int argc, char** argv) {
  ArgParser p("patterns", "-o DIR [options]",
              "Writes the three phase-shifted sinusoidal fringe patterns as DIR/i1.png, i2.png,\n"
              "i3.png, in the seed's (ThreePhase's) order and sign. Project them in that order and decode the\n"
              "captures with `fringe decode`.");
  // The patterns' options, ranges in PatternOptions::check(); with --method the absolute set's
  // in `absolute` (its period, orientation and gamma are these).
  decode::PatternOptions o;
  decode::PatternSetSpec absolute;
  std::string output;
  bool live = false;
  double z_min = 400.0, z_max = 2000.0;
  p.bind("output", output, "DIR", "output folder (created if missing)");
  p.bindFlag("live", live,
             "the cycle `fringe demo`, `run` and `record` decode by default for this rig (--calib,\n"
             "else the built-in rig) and depth window: DIR/NN-name.png, sorted names = projection\n"
             "order; frame i of a capture shows pattern i mod N; pre-compensated for the\n"
             "calibration's measured projector response, if it has one");
  p.bind("z-min", z_min, "MM", "with --live: nearest depth of the working window");
  p.bind("z-max", z_max, "MM", "with --live: farthest depth of the working window");
  p.alias('o', "output");
  p.bind("width", o.width, "PIXELS", "projector width");
  p.bind("height", o.height, "PIXELS", "projector height");
  p.bind("period", o.period, "PIXELS", "fringe period, projector pixels (>= 3)");
  p.bindChoice<decode::FringeOrientation>("orientation", o.orientation,
                                          {{"vertical", decode::FringeOrientation::kVertical},
                                           {"horizontal", decode::FringeOrientation::kHorizontal}},
                                          "vertical stripes vary along x");
  p.bind("gamma", o.gamma, "G", "projector gamma to pre-compensate (1 = linear patterns)");
  p.bindChoice<int>("bit-depth", o.bit_depth, {{"8", 8}, {"16", 16}}, "bits per pattern sample");
  addPatternSetOptions(p, absolute, false);
  p.option("calib", "FILE", "with --method: the projector size comes from this rig calibration");
  p.flag("precompensate", "with --method and --calib: pre-compensate the sinusoids for the calibration's\n"
         "measured projector response (fringe calibrate response); decode with --response precompensated");
  if (const auto code = parseCommandLine(p, "patterns", argc, argv, false)) return *code;
  Status status;
  if (output.empty()) return reportFailure("patterns", invalidArgument("missing -o DIR"));
  const auto problems = o.check();
  if (!problems.empty()) return reportFailure("patterns", invalidArgument(joinProblems(problems)));
  if (live) {
    if (p.has("method") || p.has("periods"))
      return reportFailure("patterns", invalidArgument("--live writes the live default: give it or --method, not both"));
    std::vector<std::string> window;
    if (!(z_min >= 1e-3 && z_max > z_min && z_max <= 1e7)) window.push_back("--z-min and --z-max must be depths with 0 < z-min < z-max");
    if (!window.empty()) return reportFailure("patterns", invalidArgument(joinProblems(window)));
    decode::RigCalibration rig = decode::defaultVirtualRig();
    if (p.has("calib")) {
      auto read = io::readCalibration(*p.get("calib"));
      if (!read) return reportFailure("patterns", read.status());
      rig = *read;
    }
    decode::PatternSetSpec spec;
    spec.orientation = decode::FringeOrientation::kVertical;
    spec.method = pipeline::defaultLiveMethod(rig, spec.orientation, z_min, z_max);
    spec.period = pipeline::livePeriod(rig, spec.method, spec.orientation, z_min, z_max);
    spec.projector_width = rig.projector.width;
    spec.projector_height = rig.projector.height;
    spec.marker_spacing = pipeline::liveMarkerSpacing(rig, spec, z_min, z_max);
    spec.marker_families = pipeline::liveMarkerFamilies(spec);
    // A measured projector response: the live cycle is pre-compensated for it, as the live
    // commands assume (pipeline::liveSpec).
    spec.precompensation = pipeline::livePrecompensation(rig);
    status = writePatternSet(spec, output, 8);
    if (!status.isOk()) return reportFailure("patterns", status);
    return 0;
  }
  if (!(p.has("method") || p.has("periods")) && (p.has("calib") || p.has("precompensate"))) {
    return reportFailure("patterns", invalidArgument("--calib and --precompensate apply to absolute sets: add --method"));
  }
  if (p.has("method") || p.has("periods")) {
    // An absolute set for calibrated decoding: NN-name.png in projection order.
    decode::PatternSetSpec spec = patternSetFrom(p, absolute);
    spec.projector_width = o.width;
    spec.projector_height = o.height;
    spec.precompensation.gamma = o.gamma;
    if (p.has("calib")) {
      auto rig = io::readCalibration(*p.get("calib"));
      if (!rig) return reportFailure("patterns", rig.status());
      spec.projector_width = rig->projector.width;
      spec.projector_height = rig->projector.height;
      if (p.has("precompensate")) {
        if (p.has("gamma")) return reportFailure("patterns", invalidArgument("--precompensate and --gamma both pre-compensate; give one"));
        if (rig->response.isLinear()) {
          return reportFailure("patterns", badInput("--precompensate: " + *p.get("calib") +
                                                        " has no projector response (measure one with fringe calibrate response)"));
        }
        spec.precompensation = rig->response;
      }
    } else if (p.has("precompensate")) {
      return reportFailure("patterns", invalidArgument("--precompensate needs --calib FILE with a measured response"));
    }
    // One period and orientation for both kinds of set: this command's own options.
    if (spec.periods.empty()) spec.period = o.period;
    spec.orientation = o.orientation;
    status = writePatternSet(spec, output, o.bit_depth);
    if (!status.isOk()) return reportFailure("patterns", status);
    return 0;
  }

  status = io::prepareOutputDirectory(output);
  if (!status.isOk()) return reportFailure("patterns", status);
  const std::filesystem::path dir(output);
  if (o.bit_depth == 8) {
    auto patterns = decode::generateThreePhasePatterns8(o);
    if (!patterns) return reportFailure("patterns", patterns.status());
    for (int k = 0; k < 3; ++k) {
      const std::string name = (dir / ("i" + std::to_string(k + 1) + ".png")).string();
      status = io::writePng8(name, (*patterns)[std::size_t(k)].cview(), o.width, 1);
      if (!status.isOk()) return reportFailure("patterns", status);
    }
  } else {
    auto patterns = decode::generateThreePhasePatterns16(o);
    if (!patterns) return reportFailure("patterns", patterns.status());
    for (int k = 0; k < 3; ++k) {
      const std::string name = (dir / ("i" + std::to_string(k + 1) + ".png")).string();
      status = io::writePng16(name, (*patterns)[std::size_t(k)].cview());
      if (!status.isOk()) return reportFailure("patterns", status);
    }
  }
  std::printf("wrote %s/i1.png i2.png i3.png: %dx%d, period %g px, %s fringes, gamma %g\n",
              output.c_str(), o.width, o.height, o.period, decode::toString(o.orientation),
              o.gamma);
  return 0;
}

}  // namespace fringe::tools
