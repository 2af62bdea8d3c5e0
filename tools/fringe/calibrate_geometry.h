// Shared pieces of `fringe calibrate board|camera|projector|system|check` and their live capture.
#pragma once

#include <filesystem>

#include "args.h"
#include "fringe/calibrate/board.h"
#include "fringe/core/result.h"
#include "fringe/calibrate/session.h"
#include "fringe/calibrate/virtual_session.h"

namespace fringe::tools {

int runCalibrateBoard(int argc, char** argv);
int runCalibrateCamera(int argc, char** argv);
int runCalibrateProjector(int argc, char** argv);
int runCalibrateSystem(int argc, char** argv);
int runCalibrateCheck(int argc, char** argv);

void addBoardOptions(ArgParser& p);
Result<calibrate::BoardSpec> boardFrom(const ArgParser& p);
// The virtual rig's session options from --views --seed --virtual-gamma --noise.
Result<calibrate::VirtualSessionOptions> virtualOptionsFrom(const ArgParser& p,
                                                              const calibrate::BoardSpec& board,
                                                              bool camera_only);

// Live capture (calibrate_interactive.cpp): --camera DEV (and its options), --monitor,
// --windowed, --settle-ms, --interactive (with --virtual: the window on the virtual rig).
void addInteractiveOptions(ArgParser& p);
// The camera window: SPACE (or C) captures a view, which is screened at once (found, sharp,
// new) and written to `dir`/view-NN.png when kept; Q or Enter finishes; Escape aborts.
Status captureCameraViews(ArgParser& p, const calibrate::BoardSpec& board,
                          const calibrate::ViewScreenOptions& screen,
                          const std::filesystem::path& dir);
// The same with the projector: each capture shows the method's patterns one after another
// and writes a session view (board.png, ...); session.json is rewritten after every view, so
// a session cut short stays readable.
Status captureProjectorSession(ArgParser& p, const calibrate::BoardSpec& board,
                               calibrate::ProjectorMethod method,
                               const std::filesystem::path& dir);

}  // namespace fringe::tools
