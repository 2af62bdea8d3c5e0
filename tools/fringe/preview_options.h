// The preview window's command-line options, shared by demo, run, play and view.
#pragma once

#include <memory>
#include <string>

#include "args.h"
#include "fringe/core/result.h"
#include "fringe/decode/calibration.h"
#include "fringe/render/preview_window.h"

namespace fringe::tools {

// --preview, --no-preview, --preview-colour, --preview-mesh, --preview-orbit, --screenshot.
void addPreviewOptions(ArgParser& p);
// Where the preview is: --preview forces it (an error without a display), --no-preview turns
// it off, and by default it opens when a display is available (--screenshot alone opens it
// off-screen). A null window: no preview. [z_min, z_max]: the depth colour range (0, 0: from
// the first frame).
Result<std::unique_ptr<render::PreviewWindow>> openPreview(
    const ArgParser& p, const decode::LensModel& camera, float z_min, float z_max,
    const std::string& title = "Fringe preview");
// Saves the preview's image when --screenshot asked for it.
Status saveScreenshot(const ArgParser& p, render::PreviewWindow* preview);

}  // namespace fringe::tools
