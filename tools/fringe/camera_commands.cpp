// `fringe cameras` (every V4L2 capture device: formats, sizes, rates, controls) and the camera
// options `fringe run --camera v4l2:PATH` shares.
#include <cinttypes>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "args.h"
#include "camera_options.h"
#include "commands.h"

namespace fringe::tools {
namespace {

std::string ratesText(const std::vector<double>& rates) {
  std::string out;
  for (double r : rates) {
    char b[32];
    std::snprintf(b, sizeof(b), "%s%g", out.empty() ? "" : " ", r);
    out += b;
  }
  return out;
}

void printDevice(const capture::V4l2DeviceInfo& d) {
  std::printf("%s  %s (driver %s, %s)\n", d.path.c_str(), d.card.c_str(), d.driver.c_str(),
              d.bus.c_str());
  for (const auto& f : d.formats) {
    std::printf("  %-5s %-28s%s\n", f.fourcc_text.c_str(), f.description.c_str(),
                f.usable ? "" : "  (Fringe cannot read this format)");
    for (const auto& s : f.sizes) {
      if (s.stepwise)
        std::printf("        %dx%d to %dx%d, step %dx%d\n", s.min_width, s.min_height, s.width,
                    s.height, s.step_width, s.step_height);
      else
        std::printf("        %dx%d  %s fps\n", s.width, s.height, ratesText(s.rates).c_str());
    }
  }
  if (!d.controls.empty()) std::printf("  controls (--camera-control NAME=VALUE):\n");
  for (const auto& c : d.controls) {
    std::printf("    %-32s %-7s %" PRId64 "..%" PRId64 " default %" PRId64 " now %" PRId64 "%s%s\n",
                c.name.c_str(), c.type.c_str(), c.minimum, c.maximum, c.default_value, c.value,
                c.read_only ? " read-only" : "", c.inactive ? " inactive" : "");
    for (const auto& [value, name] : c.menu)
      std::printf("        %" PRId64 ": %s\n", value, name.c_str());
  }
}

nlohmann::json deviceJson(const capture::V4l2DeviceInfo& d) {
  nlohmann::json formats = nlohmann::json::array();
  for (const auto& f : d.formats) {
    nlohmann::json sizes = nlohmann::json::array();
    for (const auto& s : f.sizes) {
      nlohmann::json j = {{"width", s.width}, {"height", s.height}, {"fps", s.rates}};
      if (s.stepwise) j["min"] = {s.min_width, s.min_height};
      sizes.push_back(j);
    }
    formats.push_back({{"fourcc", f.fourcc_text},
                       {"description", f.description},
                       {"usable", f.usable},
                       {"sizes", sizes}});
  }
  nlohmann::json controls = nlohmann::json::array();
  for (const auto& c : d.controls)
    controls.push_back({{"name", c.name},
                        {"type", c.type},
                        {"min", c.minimum},
                        {"max", c.maximum},
                        {"default", c.default_value},
                        {"value", c.value},
                        {"read_only", c.read_only}});
  return {{"path", d.path}, {"card", d.card},     {"driver", d.driver},
          {"bus", d.bus},   {"formats", formats}, {"controls", controls}};
}

}  // namespace

void addCameraOptions(ArgParser& p) {
  p.option("camera", "v4l2:PATH", "a live V4L2 camera (fringe cameras lists them)");
  p.option(
      "camera-format", "FOURCC",
      "GREY, Y16, Y12, Y10, YUYV, UYVY, NV12, NV21, YU12, YV12, MJPG (default: the best offered)");
  p.option("camera-size", "WxH", "frame size (default: the camera's current)");
  p.option("camera-fps", "FPS", "frame rate (default: the camera's current)");
  p.option("camera-buffers", "N", "driver buffers", "4");
  p.option("camera-control", "NAME=V,...",
           "controls set before streaming, e.g. auto_exposure=1,exposure_time_absolute=100");
  p.option("camera-stall-s", "S",
           "stop with an error after S seconds without a frame (0: wait for ever)", "5");
}

Result<std::unique_ptr<capture::V4l2Camera>> openCameraFrom(const ArgParser& p,
                                                            int frames_per_pattern,
                                                            int first_phase_frame) {
  capture::V4l2Options o;
  const std::string spec = *p.get("camera");
  if (spec.rfind("v4l2:", 0) != 0)
    return invalidArgument("--camera takes v4l2:PATH (e.g. v4l2:/dev/video0), got \"" + spec +
                           "\"");
  o.device = spec.substr(5);
  if (p.has("camera-format")) o.format = *p.get("camera-format");
  if (p.has("camera-size")) {
    auto size = parseSize(*p.get("camera-size"));
    if (!size) return size.status();
    o.width = size->first;
    o.height = size->second;
  }
  auto fps = p.getDouble("camera-fps", 0.0, 0.0, 10000.0);
  auto buffers = p.getInt("camera-buffers", 4, 2, 32);
  auto stall = p.getDouble("camera-stall-s", 5.0, 0.0, 86400.0);
  for (const Status* s : {&fps.status(), &buffers.status(), &stall.status()})
    if (!s->isOk()) return *s;
  o.fps = *fps;
  o.buffers = *buffers;
  o.stall_timeout_s = *stall;
  if (p.has("camera-control")) {
    std::stringstream list(*p.get("camera-control"));
    std::string item;
    while (std::getline(list, item, ',')) {
      const auto eq = item.find('=');
      char* end = nullptr;
      const long long value =
          eq == std::string::npos ? 0 : std::strtoll(item.c_str() + eq + 1, &end, 0);
      if (eq == std::string::npos || eq == 0 || !end || *end != '\0' ||
          end == item.c_str() + eq + 1)
        return invalidArgument("--camera-control takes NAME=VALUE,... (got \"" + item + "\")");
      o.controls.emplace_back(item.substr(0, eq), value);
    }
  }
  o.frames_per_pattern = frames_per_pattern;
  o.first_phase_frame = first_phase_frame;
  return capture::V4l2Camera::open(o);
}

int runCameras(int argc, char** argv) {
  ArgParser p("cameras", "[--device PATH] [--json]",
              "Lists the V4L2 capture devices (/dev/video*): driver, formats with their sizes and\n"
              "frame rates, and controls with their ranges and values. Formats Fringe cannot read\n"
              "are marked.");
  p.option("device", "PATH", "describe this device only");
  p.flag("json", "print JSON");
  if (const auto code = parseCommandLine(p, "cameras", argc, argv, false)) return *code;
  std::vector<capture::V4l2DeviceInfo> devices;
  if (p.has("device")) {
    auto d = capture::describeV4l2Device(*p.get("device"));
    if (!d) return reportFailure("cameras", d.status());
    if (!d->capture)
      return reportFailure("cameras", badInput(*p.get("device") + " (" + d->card +
                                               ") is not a video capture device"));
    devices.push_back(std::move(d.value()));
  } else {
    devices = capture::listV4l2Cameras();
  }
  if (p.has("json")) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& d : devices) out.push_back(deviceJson(d));
    std::printf("%s\n", out.dump(2, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
    return 0;
  }
  if (devices.empty()) {
    std::printf(
        "no V4L2 capture devices (/dev/video*): is the camera plugged in, and its driver "
        "loaded? (ls /dev/video*, dmesg)\n");
    return 0;
  }
  for (const auto& d : devices) printDevice(d);
  return 0;
}

}  // namespace fringe::tools
