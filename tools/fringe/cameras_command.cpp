// `fringe cameras`: every V4L2 capture device (formats, sizes, rates, controls), then the
// cameras libcamera finds.
#include <algorithm>
#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "args.h"
#include "camera_options.h"
#include "commands.h"
#include "fringe/capture/libcamera_camera.h"
#include "fringe/capture/v4l2_camera.h"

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

int runCameras(int argc, char** argv) {
  ArgParser p(
      "cameras", "[--device PATH] [--json]",
      "Lists the V4L2 capture devices (/dev/video*): driver, formats with their sizes and\n"
      "frame rates, and controls with their ranges and values; then the cameras libcamera\n"
      "finds, with their stream formats and controls. Formats Fringe cannot read are marked.");
  std::string device;  // empty: every device
  bool json = false;
  p.bind("device", device, "PATH", "describe this V4L2 device only");
  p.bindFlag("json", json, "print JSON");
  if (const auto code = parseCommandLine(p, "cameras", argc, argv, false)) return *code;
  std::vector<capture::V4l2DeviceInfo> devices;
  if (!device.empty()) {
    auto d = capture::describeV4l2Device(device);
    if (!d) return reportFailure("cameras", d.status());
    if (!d->capture)
      return reportFailure("cameras",
                           badInput(device + " (" + d->card + ") is not a video capture device"));
    devices.push_back(std::move(d.value()));
  } else {
    devices = capture::listV4l2Cameras();
  }
  // libcamera's cameras too, unless one V4L2 device was asked for.
  std::vector<capture::LibcameraInfo> lc_cameras;
  std::string lc_error;
  if (device.empty()) {
    auto listed = capture::listLibcameraCameras();
    if (listed) {
      lc_cameras = std::move(listed.value());
    } else {
      lc_error = listed.status().message();
    }
  }
  if (json) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& d : devices) out.push_back(deviceJson(d));
    for (const auto& c : lc_cameras) {
      nlohmann::json formats = nlohmann::json::array();
      for (const auto& f : c.formats)
        formats.push_back({{"format", f.format},
                           {"usable", f.usable},
                           {"min", {f.min_width, f.min_height}},
                           {"max", {f.max_width, f.max_height}},
                           {"sizes", f.sizes}});
      out.push_back({{"libcamera", c.index},
                     {"id", c.id},
                     {"model", c.model},
                     {"formats", formats},
                     {"controls", c.controls}});
    }
    std::printf("%s\n", out.dump(2, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
    return 0;
  }
  if (devices.empty())
    std::printf(
        "no V4L2 capture devices (/dev/video*): is the camera plugged in, and its driver loaded? "
        "(ls "
        "/dev/video*, dmesg)\n");
  for (const auto& d : devices) printDevice(d);
  if (!device.empty()) return 0;
  if (!lc_error.empty()) std::printf("libcamera: %s\n", lc_error.c_str());
  if (lc_cameras.empty() && lc_error.empty()) std::printf("libcamera: no cameras\n");
  for (const auto& c : lc_cameras) {
    std::printf("libcamera:%d  '%s'%s%s (--camera libcamera:%d)\n", c.index, c.id.c_str(),
                c.model.empty() ? "" : " model ", c.model.c_str(), c.index);
    for (const auto& f : c.formats)
      std::printf("  %-8s %dx%d to %dx%d%s\n", f.format.c_str(), f.min_width, f.min_height,
                  f.max_width, f.max_height, f.usable ? "" : "  (Fringe cannot read this format)");
    std::string names;
    for (const auto& n : c.controls) names += (names.empty() ? "" : ", ") + n;
    if (!names.empty()) std::printf("  controls: %s\n", names.c_str());
  }
  return 0;
}

}  // namespace fringe::tools
