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

namespace fringe::tools {

class ArgParser;

inline constexpr const char* kDefaultLiveScene = "head at=0,0,800 sway=4,12,0 period=60";

// --workers, --ring, --no-write, --record*, --ply, --no-motion-rule, --temporal-*,
// --self-check, --quiet and the preview's options, bound to `o`'s fields (their defaults are
// the struct's; parsing writes them).
void addPipelineOptions(ArgParser& p, pipeline::PipelineOptions& o);
// After parsing: the options that are not a field of their own (--record-depth,
// --record-compression, --no-write; `output` is the folder of the per-frame export), then the
// pipeline's and the recorder's check(), every problem in one line.
Status pipelineOptionsFrom(const ArgParser& p, pipeline::PipelineOptions& o,
                           const std::string& output);
// The calibration as the YAML text of its file (for the recording's attachment).
Result<std::string> calibrationYaml(const decode::RigCalibration& rig);
// --exposure-ms, --sync-latency-ms, --timing-sigma-ms.
void addSoftwareSyncOptions(ArgParser& p);
Result<sync::MatchOptions> matchOptionsFrom(const ArgParser& p, double default_latency_ms);
void printExposureAdvice(const char* command, const sync::ExposurePlan& plan);

}  // namespace fringe::tools
