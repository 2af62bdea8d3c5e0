// The preview window's command-line options, shared by demo, run, play and view.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "args.h"
#include "fringe/core/result.h"
#include "fringe/decode/calibration.h"
#include "fringe/render/preview_window.h"

namespace fringe::tools {

// What the command line asks of the preview. Where it opens: `force` (--preview) opens it (an
// error without a display), `off` (--no-preview) never, and by default it opens when a display
// is available; `screenshot` alone opens it off-screen.
struct PreviewChoice {
  bool force = false, off = false;
  render::ColourMode colour = render::PreviewOptions().colour;
  bool mesh = false;                                       // a grid mesh instead of points
  std::string screenshot;                                  // PNG written at the end; empty: none
  std::optional<std::pair<double, double>> orbit_degrees;  // yaw, pitch
};

// --preview, --no-preview, --preview-colour, --preview-mesh, --preview-orbit, --screenshot,
// bound to `choice`.
void addPreviewOptions(ArgParser& p, PreviewChoice& choice);
// The window `choice` asks for; a null window: no preview. [z_min, z_max]: the depth colour
// range (0, 0: from the first frame).
Result<std::unique_ptr<render::PreviewWindow>> openPreview(
    const PreviewChoice& choice, const decode::LensModel& camera, float z_min, float z_max,
    const std::string& title = "Fringe preview");
// Saves the preview's image when --screenshot asked for it.
Status saveScreenshot(const PreviewChoice& choice, render::PreviewWindow* preview);

}  // namespace fringe::tools
