// What the live commands (`fringe demo`, `run`, `record`) share on the command line: the
// pipeline and recorder options, the software-sync options, and the advice printed about a
// camera's exposure. The run loop itself is a library's: pipeline/runner.h.
#pragma once

#include <string>

#include "fringe/core/result.h"
#include "fringe/decode/calibration.h"
#include "fringe/io/depth_recorder.h"
#include "fringe/pipeline/pipeline.h"
#include "fringe/sync/exposure_guidance.h"
#include "fringe/sync/frame_matcher.h"
#include "preview_options.h"

namespace fringe::tools {

class ArgParser;

inline constexpr const char* kDefaultLiveScene = "head at=0,0,800 sway=4,12,0 period=60";

// What every live command's command line sets beyond its own options: the pipeline's and the
// recorder's settings, the preview, and two switches.
struct LiveOptions {
  pipeline::PipelineOptions pipeline;
  PreviewChoice preview;
  bool no_write = false;  // decode only: no per-frame export
  bool quiet = false;     // no statistics line each second
};

// --workers, --ring, --no-write, --record*, --ply, --no-motion-rule, --temporal-*,
// --self-check, --quiet and the preview's options, bound to `o`'s fields (their defaults are
// the structs'; parsing writes them).
void addPipelineOptions(ArgParser& p, LiveOptions& o);
// --record-depth, --record-depth-scale and --record-compression bound to the recorder's fields.
void addRecordingFormatOptions(ArgParser& p, io::RecorderOptions& r);
// After parsing: the per-frame export goes to `output` unless --no-write, then the pipeline's
// and the recorder's check(), every problem in one line.
Status pipelineOptionsFrom(LiveOptions& o, const std::string& output);
// The calibration as the YAML text of its file (for the recording's attachment).
Result<std::string> calibrationYaml(const decode::RigCalibration& rig);
// The matcher options the live commands start from: MatchOptions' own, with the exposure of a
// typical camera at 60 fps (the matcher cannot know the camera's; --exposure-ms says it).
sync::MatchOptions defaultMatchOptions();
// --exposure-ms, --sync-latency-ms, --timing-sigma-ms, in milliseconds, bound to `m`'s fields
// (the defaults --help shows are `m`'s; the ranges are MatchOptions::check()'s). The latency
// has no default of its own: `latency_default` tells --help what stands when it is not given
// (the command sets m.latency_s then, or requires the option).
void addSoftwareSyncOptions(ArgParser& p, sync::MatchOptions& m,
                            const std::string& latency_default);
void printExposureAdvice(const char* command, const sync::ExposurePlan& plan);

}  // namespace fringe::tools
