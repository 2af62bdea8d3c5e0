// See preview_options.h.
#include "preview_options.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <utility>

#include "fringe/io/writers.h"

namespace fringe::tools {
namespace {

constexpr std::pair<const char*, render::ColourMode> kColourNames[] = {
    {"texture", render::ColourMode::kTexture},
    {"depth", render::ColourMode::kDepth},
    {"confidence", render::ColourMode::kConfidence}};

}  // namespace

void addPreviewOptions(ArgParser& p, PreviewChoice& choice) {
  p.bindFlag("preview", choice.force,
             "open the live preview window (default: when a display is available)");
  p.bindFlag("no-preview", choice.off, "no preview window");
  std::vector<std::pair<std::string, render::ColourMode>> colours;
  for (const auto& [name, mode] : kColourNames) colours.emplace_back(name, mode);
  p.bindChoice("preview-colour", choice.colour, std::move(colours),
               "what colours the preview's points");
  p.bind("screenshot", choice.screenshot, "PNG",
         "save the preview as it was at the end (off-screen unless --preview)");
  p.bindWith(
      "preview-orbit", "YAW,PITCH", "start the preview's view turned by these degrees", "0,0",
      [&choice](const std::string& v) {
        double yaw = 0, pitch = 0;
        char extra = 0;
        if (std::sscanf(v.c_str(), "%lf,%lf%c", &yaw, &pitch, &extra) != 2 || !std::isfinite(yaw) ||
            !std::isfinite(pitch))
          return invalidArgument("--preview-orbit takes YAW,PITCH in degrees (got \"" + v + "\")");
        choice.orbit_degrees = std::make_pair(yaw, pitch);
        return Status::ok();
      });
  p.bindFlag("preview-mesh", choice.mesh,
             "show the depth as a grid mesh instead of points (M toggles)");
}

Result<std::unique_ptr<render::PreviewWindow>> openPreview(const PreviewChoice& choice,
                                                           const decode::LensModel& camera,
                                                           float z_min, float z_max,
                                                           const std::string& title) {
  if (choice.off) return std::unique_ptr<render::PreviewWindow>();
  const bool screenshot = !choice.screenshot.empty();
  if (!choice.force && !screenshot && !render::displayAvailable())
    return std::unique_ptr<render::PreviewWindow>();
  render::PreviewOptions options;
  options.title = title;
  options.z_min_mm = z_min;
  options.z_max_mm = z_max;
  options.visible = !screenshot || choice.force;
  options.colour = choice.colour;
  if (choice.mesh) options.geometry = render::Geometry::kMesh;
  auto window = render::PreviewWindow::open(camera, options);
  if (!window) return window.status();
  if (choice.orbit_degrees) {
    // Degrees, as a drag would turn it (0.3 degrees per pixel).
    const auto [yaw, pitch] = *choice.orbit_degrees;
    (*window)->camera().rotate(float(yaw / 0.3), float(-pitch / 0.3));
  }
  return std::move(window.value());
}

Status saveScreenshot(const PreviewChoice& choice, render::PreviewWindow* preview) {
  if (!preview || choice.screenshot.empty()) return Status::ok();
  int w = 0, h = 0;
  const Image<uint8_t> rgb = preview->readPixels(&w, &h);
  return io::writePng8(choice.screenshot, rgb.cview(), w, 3);
}

}  // namespace fringe::tools
