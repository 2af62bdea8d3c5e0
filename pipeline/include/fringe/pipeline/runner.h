// The run loop every live command shares (demo, run, record): start the pipeline, poll it on
// the calling (main) thread until its source ends, the time is up, a signal arrives (SIGINT,
// SIGTERM: a clean stop, see core/stop_signal.h) or the preview window or projector loop asks
// to stop; print the statistics line once a second; feed the preview (the newest depth frame,
// never waiting) and run the projector tick. Then the summary: printed, as JSON, and the exit
// code the totals deserve.
//
// Threading: runToEnd() runs on the main thread (GLFW windows must); the pipeline's stages are
// its own threads. The preview and the tick are borrowed and used on the calling thread only.
#pragma once

#include <cstdio>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fringe/decode/depth_frame.h"
#include "fringe/pipeline/pipeline.h"
#include "fringe/pipeline/timeline_assigner.h"

namespace fringe::render {
class PreviewWindow;
}

namespace fringe::pipeline {

struct RunLoopOptions {
  bool quiet = false;          // no statistics line each second
  double seconds_limit = 0.0;  // stop after this long; 0: when the source ends or a signal
  // Kept updated with the newest depth frame (the demo compares the last one with the truth).
  decode::SharedDepthFrame* last_frame = nullptr;
  render::PreviewWindow* preview = nullptr;  // borrowed; shows the newest frame and a HUD
  std::string record_path;                   // the recording, for the HUD's disk-space line
  // Runs once per loop turn in place of the idle sleep — the projector loop: one flip per
  // call, blocking to the vsync; false stops the run with `why`.
  std::function<bool(std::string& why)> tick;
};

// Runs `pipe` (not started yet) to its end; returns its totals after it stopped in order.
PipelineTotals runToEnd(Pipeline& pipe, const RunLoopOptions& options);

// One line of rates, queue depths, drops by reason, restarts and latency since `before`.
std::string statisticsLine(const Pipeline& pipe, const PipelineTotals& now,
                           const PipelineTotals& before, double dt);

// The summary: what came in, what went out, every drop by reason, the writer and recorder.
void printSummary(const char* command, const PipelineTotals& totals, const std::string& output);
nlohmann::json summaryJson(const PipelineTotals& totals);
// The sync line (frames matched to the projector's flips) printed, and added to `summary`.
void printSyncSummary(const char* command, const TimelineAssigner::Stats& stats,
                      nlohmann::json& summary);
// 0; 1 for a source, writer or recorder error or accounting that does not add up; 130 after
// SIGINT, 143 after SIGTERM.
int exitCodeFor(const PipelineTotals& totals);

// The run configuration a recording keeps (configuration.json): the command's own settings
// `j` plus every pipeline and recorder option, so a take says exactly how it was made.
nlohmann::json withPipelineSettings(nlohmann::json j, const PipelineOptions& options);

}  // namespace fringe::pipeline
