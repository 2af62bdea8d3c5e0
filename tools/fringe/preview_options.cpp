// See preview_options.h.
#include "preview_options.h"

#include <cmath>
#include <cstdio>

#include "fringe/io/writers.h"

namespace fringe::tools {

void addPreviewOptions(ArgParser& p) {
  p.flag("preview", "open the live preview window (default: when a display is available)");
  p.flag("no-preview", "no preview window");
  p.option("preview-colour", "texture|depth|confidence", "what colours the preview's points",
           "texture");
  p.option("screenshot", "PNG",
           "save the preview as it was at the end (off-screen unless --preview)");
  p.option("preview-orbit", "YAW,PITCH", "start the preview's view turned by these degrees", "0,0");
  p.flag("preview-mesh", "show the depth as a grid mesh instead of points (M toggles)");
}

Result<std::unique_ptr<render::PreviewWindow>> openPreview(const ArgParser& p,
                                                           const decode::LensModel& camera,
                                                           float z_min, float z_max,
                                                           const std::string& title) {
  if (p.has("no-preview")) return std::unique_ptr<render::PreviewWindow>();
  if (!p.has("preview") && !p.has("screenshot") && !render::displayAvailable())
    return std::unique_ptr<render::PreviewWindow>();
  render::PreviewOptions options;
  options.title = title;
  options.z_min_mm = z_min;
  options.z_max_mm = z_max;
  options.visible = !p.has("screenshot") || p.has("preview");
  if (p.has("preview-colour")) {
    const std::string c = *p.get("preview-colour");
    if (c == "texture")
      options.colour = render::ColourMode::kTexture;
    else if (c == "depth")
      options.colour = render::ColourMode::kDepth;
    else if (c == "confidence")
      options.colour = render::ColourMode::kConfidence;
    else
      return invalidArgument("--preview-colour must be texture, depth or confidence");
  }
  if (p.has("preview-mesh")) options.geometry = render::Geometry::kMesh;
  auto window = render::PreviewWindow::open(camera, options);
  if (!window) return window.status();
  if (p.has("preview-orbit")) {
    // Degrees, as a drag would turn it (0.3 degrees per pixel).
    const std::string v = *p.get("preview-orbit");
    double yaw = 0, pitch = 0;
    char extra = 0;
    if (std::sscanf(v.c_str(), "%lf,%lf%c", &yaw, &pitch, &extra) != 2 || !std::isfinite(yaw) ||
        !std::isfinite(pitch))
      return invalidArgument("--preview-orbit takes YAW,PITCH in degrees (got \"" + v + "\")");
    (*window)->camera().rotate(float(yaw / 0.3), float(-pitch / 0.3));
  }
  return std::move(window.value());
}

Status saveScreenshot(const ArgParser& p, render::PreviewWindow* preview) {
  if (!preview || !p.has("screenshot")) return Status::ok();
  int w = 0, h = 0;
  const Image<uint8_t> rgb = preview->readPixels(&w, &h);
  return io::writePng8(*p.get("screenshot"), rgb.cview(), w, 3);
}

}  // namespace fringe::tools
