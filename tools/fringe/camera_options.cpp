// The camera options `fringe run --camera` takes (see camera_options.h).
#include "camera_options.h"

#include <algorithm>
#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "args.h"
#include "commands.h"
#include "fringe/capture/libcamera_camera.h"
#include "fringe/capture/v4l2_camera.h"

namespace fringe::tools {

void addCameraOptions(ArgParser& p) {
  p.option("camera", "v4l2:PATH|libcamera:ID",
           "a live camera: a V4L2 device, or a libcamera camera by id or number (fringe cameras "
           "lists both)");
  p.option("camera-format", "FOURCC",
           "V4L2: GREY, Y16, Y12, Y10, YUYV, UYVY, NV12, NV21, YU12, YV12, RGB3, BGR3, MJPG; "
           "libcamera: its names "
           "(R8, YUYV, NV12, BGR888, ...) (default: the best offered)");
  p.option("camera-size", "WxH", "frame size (default: the camera's current)");
  p.option("camera-fps", "FPS", "frame rate (default: the camera's current)");
  p.option("camera-buffers", "N", "driver buffers", "4");
  p.option(
      "camera-control", "NAME=V,...",
      "controls set before streaming: V4L2 names (auto_exposure=1,exposure_time_absolute=100) or "
      "libcamera's ExposureTime=US,AnalogueGain=G");
  p.option("camera-stall-s", "S",
           "stop with an error after S seconds without a frame (0: wait for ever)", "5");
  p.option("camera-config", "JSON",
           "camera settings from a file: {\"camera\": \"v4l2:/dev/video0\", \"format\": \"GREY\", "
           "\"size\": "
           "\"640x480\", \"fps\": 60, \"controls\": {\"exposure_time_absolute\": 100}} (options "
           "given here win)");
  p.option("camera-reconnect", "S",
           "V4L2: when the camera is unplugged, wait up to S seconds for it to come back and go on "
           "(0: stop)",
           "0");
}

Status applyCameraConfig(ArgParser& p) {
  if (!p.has("camera-config")) return Status::ok();
  const std::string path = *p.get("camera-config");
  std::ifstream in(path);
  if (!in) return notFound("cannot open camera config " + path + ": " + std::strerror(errno));
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object())
    return badInput("camera config " + path + " is not a JSON object");
  // Keys and the options they stand for; what the command line gives wins.
  const std::vector<std::pair<std::string, std::string>> keys = {
      {"camera", "camera"},
      {"format", "camera-format"},
      {"size", "camera-size"},
      {"fps", "camera-fps"},
      {"buffers", "camera-buffers"},
      {"stall_s", "camera-stall-s"},
      {"reconnect_s", "camera-reconnect"},
      {"controls", "camera-control"}};
  std::string known;
  for (const auto& [key, option] : keys) known += (known.empty() ? "" : ", ") + key;
  for (const auto& [key, value] : j.items()) {
    const auto it =
        std::find_if(keys.begin(), keys.end(), [&](const auto& k) { return k.first == key; });
    if (it == keys.end())
      return badInput("camera config " + path + ": unknown key \"" + key + "\" (known: " + known +
                      ")");
    const std::string& option = it->second;
    if (key == "controls") {
      if (!value.is_object())
        return badInput("camera config " + path +
                        ": \"controls\" must be an object of name: integer");
      std::string list;
      for (const auto& [name, v] : value.items()) {
        if (!v.is_number_integer())
          return badInput("camera config " + path + ": control \"" + name +
                          "\" must be an integer");
        list += (list.empty() ? "" : ",") + name + "=" + std::to_string(v.get<long long>());
      }
      // The command line's controls come after, so they win over the file's.
      if (p.has(option)) list += (list.empty() ? "" : ",") + *p.get(option);
      if (!list.empty()) FRINGE_RETURN_IF_ERROR(p.set(option, list));
      continue;
    }
    if (p.has(option)) continue;
    if (value.is_string()) {
      FRINGE_RETURN_IF_ERROR(p.set(option, value.get<std::string>()));
    } else if (value.is_number() && key != "camera" && key != "format" && key != "size") {
      FRINGE_RETURN_IF_ERROR(p.set(option, value.dump()));
    } else {
      return badInput("camera config " + path + ": \"" + key + "\" has the wrong type");
    }
  }
  return Status::ok();
}

Result<std::unique_ptr<capture::FrameSource>> openCameraFrom(const ArgParser& p,
                                                             int frames_per_pattern,
                                                             int first_phase_frame) {
  const std::string spec = *p.get("camera");
  const bool v4l2 = spec.rfind("v4l2:", 0) == 0, libcamera = spec.rfind("libcamera:", 0) == 0;
  if (!v4l2 && !libcamera)
    return invalidArgument(
        "--camera takes v4l2:PATH (e.g. v4l2:/dev/video0) or libcamera:ID (e.g. libcamera:1), got "
        "\"" +
        spec + "\"");
  int width = 0, height = 0;
  if (p.has("camera-size")) {
    auto size = parseSize(*p.get("camera-size"));
    if (!size) return size.status();
    width = size->first;
    height = size->second;
  }
  auto fps = p.getDouble("camera-fps", 0.0, 0.0, 10000.0);
  auto buffers = p.getInt("camera-buffers", 4, 2, 32);
  auto stall = p.getDouble("camera-stall-s", 5.0, 0.0, 86400.0);
  auto reconnect = p.getDouble("camera-reconnect", 0.0, 0.0, 86400.0);
  for (const Status* s : {&fps.status(), &buffers.status(), &stall.status(), &reconnect.status()})
    if (!s->isOk()) return *s;
  std::vector<std::pair<std::string, long long>> controls;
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
      controls.emplace_back(item.substr(0, eq), value);
    }
  }
  // What both backends take alike.
  auto common = [&](auto& o) {
    if (p.has("camera-format")) o.format = *p.get("camera-format");
    o.width = width;
    o.height = height;
    o.fps = *fps;
    o.buffers = *buffers;
    o.stall_timeout_s = *stall;
    o.frames_per_pattern = frames_per_pattern;
    o.first_phase_frame = first_phase_frame;
  };
  if (libcamera) {
    capture::LibcameraOptions o;
    o.camera = spec.substr(10);
    common(o);
    for (const auto& [name, value] : controls) {
      if (name == "ExposureTime") {
        o.exposure_us = value;
      } else if (name == "AnalogueGain") {
        o.gain = double(value);
      } else {
        return invalidArgument(
            "a libcamera camera takes --camera-control ExposureTime=US and AnalogueGain=G (got \"" +
            name + "\")");
      }
    }
    auto cam = capture::LibcameraCamera::open(o);
    if (!cam) return cam.status();
    return std::unique_ptr<capture::FrameSource>(std::move(cam.value()));
  }
  capture::V4l2Options o;
  o.device = spec.substr(5);
  common(o);
  o.reconnect_s = *reconnect;
  for (const auto& [name, value] : controls) o.controls.emplace_back(name, int64_t(value));
  auto cam = capture::V4l2Camera::open(o);
  if (!cam) return cam.status();
  return std::unique_ptr<capture::FrameSource>(std::move(cam.value()));
}

}  // namespace fringe::tools
