// The fringe subcommands. Each takes the arguments after its name and returns the process exit
// code: 0 success, 2 usage or bad input, 1 runtime failure. Errors are one line on stderr.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "fringe/capture/scene.h"
#include "fringe/core/result.h"
#include "fringe/decode/calibration.h"
#include "fringe/decode/decoder.h"
#include "fringe/decode/metric_decoder.h"
#include "fringe/decode/pattern_set.h"
#include "fringe/io/image_io.h"

namespace fringe::tools {

// A command: the arguments after its name in, the process exit code out.
using CommandFunction = int (*)(int argc, char** argv);

int runDecode(int argc, char** argv);
int runPatterns(int argc, char** argv);
int runDemo(int argc, char** argv);
int runStillDemo(int argc, char** argv);
int runRun(int argc, char** argv);
int runInfo(int argc, char** argv);
int runRecover(int argc, char** argv);
int runExport(int argc, char** argv);
int runPlay(int argc, char** argv);
int runView(int argc, char** argv);
int runRecord(int argc, char** argv);
int runMonitors(int argc, char** argv);
int runCameras(int argc, char** argv);
int runProject(int argc, char** argv);
int runBench(int argc, char** argv);
int runSimulate(int argc, char** argv);
int runCalibrate(int argc, char** argv);
int runSync(int argc, char** argv);
int runLatency(int argc, char** argv);
int benchDecode(int argc, char** argv);
int benchPipeline(int argc, char** argv);
int benchRecord(int argc, char** argv);
int benchPreview(int argc, char** argv);
int benchCapture(int argc, char** argv);
int benchSync(int argc, char** argv);
int benchCalibration(int argc, char** argv);
int benchStartup(int argc, char** argv);

// Prints "fringe <command>: <message>" and returns the exit code for the status.
int reportFailure(const std::string& command, const Status& status);

class ArgParser;
// Parses a subcommand's arguments. Returns an exit code when the command should stop there:
// 0 after printing --help, 2 after reporting a usage error (including stray positional
// arguments when the command takes none). Returns nullopt to carry on.
std::optional<int> parseCommandLine(ArgParser& parser, const std::string& command, int argc,
                                    char** argv, bool takes_positionals);

// What `fringe decode` writes, shared with `fringe demo`.
struct OutputSelection {
  bool ply = true, obj = true, exr = true, png = true;
  bool ascii_ply = false;
  double mesh_max_step = -1.0;  // depth units; < 0: a quarter of |zscale|
};
Result<OutputSelection> parseFormats(const std::string& list);

struct DecodeJob {
  std::vector<std::string> inputs;  // file names, for the report
  std::string output_dir;
  decode::DecodeOptions options;
  OutputSelection outputs;
  double load_ms = 0.0;
};

// Decodes three loaded frames and writes DIR/cloud.ply, mesh.obj, depth.exr, phase.exr,
// depth.png, texture.png and report.json. Prints one summary line to stdout.
Status decodeAndWrite(const DecodeJob& job, const std::array<io::LoadedImage, 3>& frames);

// Calibrated decoding (`fringe decode --calib`): the pattern-set options, reading every frame.
// --method (whose default is set here: Gray code), --periods, --no-gray-inverse and, when asked,
// --period and --orientation, bound to `spec`; its ranges are PatternSetSpec::check()'s.
void addPatternSetOptions(ArgParser& parser, decode::PatternSetSpec& spec,
                          bool with_period_and_orientation);
// The set the parsed options describe: `bound` with --periods' multi-frequency choice applied.
decode::PatternSetSpec patternSetFrom(const ArgParser& parser, decode::PatternSetSpec bound);
// --calib FILE, or the built-in virtual rig; --scene SPEC|FILE, or the built-in scene.
Result<decode::RigCalibration> calibrationFrom(const ArgParser& parser);
Result<capture::SceneSpec> sceneFrom(const ArgParser& parser);
Status writePatternSet(const decode::PatternSetSpec& spec, const std::string& dir, int bit_depth);
// Decodes `files`, the frames of options.patterns, with `rig` (read from `calib_path`) and
// writes DIR/cloud.ply, ... and report.json. `options` must pass check(); `response` names
// the handling of the projector response for the report (table, precompensated or none).
Status metricDecodeAndWrite(const std::string& calib_path, const decode::RigCalibration& rig,
                            const decode::MetricDecodeOptions& options, const std::string& response,
                            const std::vector<std::string>& files, const std::string& output_dir,
                            const OutputSelection& outputs);

}  // namespace fringe::tools
