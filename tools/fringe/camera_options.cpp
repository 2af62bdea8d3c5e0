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
#include "option_checks.h"

namespace fringe::tools {

std::vector<std::string> CameraOptions::check() const {
  std::vector<std::string> problems;
  if (!camera.empty() && camera.rfind("v4l2:", 0) != 0 && camera.rfind("libcamera:", 0) != 0)
    problems.push_back(
        "--camera takes v4l2:PATH (e.g. v4l2:/dev/video0) or libcamera:ID (e.g. libcamera:1), "
        "got \"" +
        camera + "\"");
  checkRange(problems, "camera-fps", settings.fps, 0.0, 10000.0);
  checkRange(problems, "camera-buffers", settings.buffers, 2, 32);
  checkRange(problems, "camera-stall-s", settings.stall_timeout_s, 0.0, 86400.0);
  checkRange(problems, "camera-reconnect", settings.reconnect_s, 0.0, 86400.0);
  return problems;
}

void addCameraOptions(ArgParser& p, CameraOptions& o) {
  capture::V4l2Options& s = o.settings;
  p.bind("camera", o.camera, "v4l2:PATH|libcamera:ID",
         "a live camera: a V4L2 device, or a libcamera camera by id or number (fringe cameras "
         "lists both)");
  p.bind("camera-format", s.format, "FOURCC",
         "V4L2: GREY, Y16, Y12, Y10, YUYV, UYVY, NV12, NV21, YU12, YV12, RGB3, BGR3, MJPG; "
         "libcamera: its names (R8, YUYV, NV12, BGR888, ...) (default: the best offered)");
  p.bindWith("camera-size", "WxH", "frame size (default: the camera's current)", "",
             [&s](const std::string& text) {
               auto size = parseSize(text);
               if (!size) return invalidArgument("--camera-size: " + size.status().message());
               s.width = size->first;
               s.height = size->second;
               return Status::ok();
             });
  p.bind("camera-fps", s.fps, "FPS", "frame rate (0: the camera's current)");
  p.bind("camera-buffers", s.buffers, "N", "driver buffers");
  p.bind("camera-control", o.controls, "NAME=V,...",
         "controls set before streaming: V4L2 names (auto_exposure=1,exposure_time_absolute=100) "
         "or libcamera's ExposureTime=US,AnalogueGain=G");
  p.bind("camera-stall-s", s.stall_timeout_s, "S",
         "stop with an error after S seconds without a frame (0: wait for ever)");
  p.bind("camera-config", o.config, "JSON",
         "camera settings from a file: {\"camera\": \"v4l2:/dev/video0\", \"format\": \"GREY\", "
         "\"size\": \"640x480\", \"fps\": 60, \"controls\": {\"exposure_time_absolute\": 100}} "
         "(options given here win)");
  p.bind("camera-reconnect", s.reconnect_s, "S",
         "V4L2: when the camera is unplugged, wait up to S seconds for it to come back and go on "
         "(0: stop)");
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

Result<std::unique_ptr<capture::FrameSource>> openCamera(const CameraOptions& o,
                                                         int frames_per_pattern,
                                                         int first_phase_frame) {
  if (const auto problems = o.check(); !problems.empty())
    return invalidArgument(joinProblems(problems));
  if (o.camera.empty()) return invalidArgument("no --camera given");
  std::vector<std::pair<std::string, long long>> controls;
  std::stringstream list(o.controls);
  std::string item;
  while (std::getline(list, item, ',')) {
    const auto eq = item.find('=');
    char* end = nullptr;
    const long long value =
        eq == std::string::npos ? 0 : std::strtoll(item.c_str() + eq + 1, &end, 0);
    if (eq == std::string::npos || eq == 0 || !end || *end != '\0' || end == item.c_str() + eq + 1)
      return invalidArgument("--camera-control takes NAME=VALUE,... (got \"" + item + "\")");
    controls.emplace_back(item.substr(0, eq), value);
  }
  if (o.camera.rfind("libcamera:", 0) == 0) {
    capture::LibcameraOptions lc;
    lc.camera = o.camera.substr(10);
    lc.format = o.settings.format;
    lc.width = o.settings.width;
    lc.height = o.settings.height;
    lc.fps = o.settings.fps;
    lc.buffers = o.settings.buffers;
    lc.stall_timeout_s = o.settings.stall_timeout_s;
    lc.frames_per_pattern = frames_per_pattern;
    lc.first_phase_frame = first_phase_frame;
    for (const auto& [name, value] : controls) {
      if (name == "ExposureTime") {
        lc.exposure_us = value;
      } else if (name == "AnalogueGain") {
        lc.gain = double(value);
      } else {
        return invalidArgument(
            "a libcamera camera takes --camera-control ExposureTime=US and AnalogueGain=G (got \"" +
            name + "\")");
      }
    }
    auto cam = capture::LibcameraCamera::open(lc);
    if (!cam) return cam.status();
    return std::unique_ptr<capture::FrameSource>(std::move(cam.value()));
  }
  capture::V4l2Options v4l2 = o.settings;
  v4l2.device = o.camera.substr(5);
  v4l2.frames_per_pattern = frames_per_pattern;
  v4l2.first_phase_frame = first_phase_frame;
  for (const auto& [name, value] : controls) v4l2.controls.emplace_back(name, int64_t(value));
  auto cam = capture::V4l2Camera::open(v4l2);
  if (!cam) return cam.status();
  return std::unique_ptr<capture::FrameSource>(std::move(cam.value()));
}

}  // namespace fringe::tools
