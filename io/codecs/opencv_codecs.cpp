// The codecs plugin's loader; see opencv_codecs.h.
#include "fringe/io/opencv_codecs.h"

#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>

#include "../plugin/opencv_codecs_api.h"  // the plugin's C interface

namespace fringe::io::codecs {
namespace {

using plugin::OpenCvCodecsApi;

struct Loaded {
  const OpenCvCodecsApi* api = nullptr;
  Status status = Status::ok();
};

std::filesystem::path runningProgramDir() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path() : exe.parent_path();
}

Loaded open() {
  constexpr const char* kName = "libfringe_opencv_codecs.so";
  std::vector<std::string> candidates;
  if (const char* file = std::getenv("FRINGE_CODECS_PLUGIN"); file != nullptr && *file != '\0') {
    candidates.emplace_back(file);  // asked for: that one only
  } else {
#ifdef FRINGE_CODECS_PLUGIN_PATH
    candidates.emplace_back(FRINGE_CODECS_PLUGIN_PATH);
#endif
    const auto dir = runningProgramDir();
    if (!dir.empty()) {
      candidates.push_back((dir / kName).string());
      candidates.push_back((dir / ".." / "lib" / "fringe" / kName).string());
    }
  }
  std::string tried;
  for (const auto& path : candidates) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
      tried += (tried.empty() ? "" : ", ") + path + " (missing)";
      continue;
    }
    // Local: the plugin's OpenCV I/O symbols stay out of the program's namespace.
    void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle == nullptr) {
      const char* why = ::dlerror();
      tried += (tried.empty() ? "" : ", ") + path + " (" + (why ? why : "dlopen failed") + ")";
      continue;
    }
    using Entry = const OpenCvCodecsApi* (*)();
    auto entry = reinterpret_cast<Entry>(::dlsym(handle, "fringe_opencv_codecs_api"));
    const OpenCvCodecsApi* api = entry ? entry() : nullptr;
    if (api == nullptr || api->version != plugin::kFringeOpenCvCodecsVersion) {
      tried += (tried.empty() ? "" : ", ") + path + " (another build's plugin)";
      ::dlclose(handle);
      continue;
    }
    return {api, Status::ok()};  // kept open for the process's life
  }
  return {nullptr,
          internalError("OpenCV's image codecs cannot be loaded: no usable " + std::string(kName) +
                        " (tried " + tried + "; set FRINGE_CODECS_PLUGIN to its path)")};
}

const Loaded& loaded() {
  static const Loaded instance = open();  // once, thread-safe
  return instance;
}

}  // namespace

Status load() {
  return loaded().status;
}

Result<cv::Mat> imread(const std::string& path, int flags) {
  const Loaded& l = loaded();
  if (!l.api) return l.status;
  return l.api->imread(path, flags);
}

Status imdecode(const cv::Mat& encoded, int flags, cv::Mat& out) {
  const Loaded& l = loaded();
  if (!l.api) return l.status;
  l.api->imdecode(encoded, flags, &out);
  return Status::ok();
}

Result<bool> imencode(const std::string& extension, const cv::Mat& image, std::vector<uint8_t>& out,
                      const std::vector<int>& params) {
  const Loaded& l = loaded();
  if (!l.api) return l.status;
  return l.api->imencode(extension, image, &out, params);
}

Result<std::unique_ptr<VideoReader>> VideoReader::open(const std::string& path, int api) {
  const Loaded& l = loaded();
  if (!l.api) return l.status;
  void* video = l.api->video_open(path, api);
  if (video == nullptr) return badInput(path + ": not a readable video file");
  return std::unique_ptr<VideoReader>(new VideoReader(video));
}

VideoReader::~VideoReader() {
  loaded().api->video_close(video_);
}

bool VideoReader::read(cv::Mat& frame) {
  return loaded().api->video_read(video_, &frame);
}

bool VideoReader::set(int property, double value) {
  return loaded().api->video_set(video_, property, value);
}

double VideoReader::get(int property) const {
  return loaded().api->video_get(video_, property);
}

}  // namespace fringe::io::codecs
