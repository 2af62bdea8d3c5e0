// `fringe bench capture`: the V4L2/libcamera backends' per-frame work on a driver buffer.
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../fringe/args.h"
#include "../fringe/commands.h"
#include "../fringe/option_checks.h"
#include "allocation_counter.h"
#include "baselines.h"
#include "bench_stats.h"
#include "bench_support.h"
#include "fringe/capture/synthetic_fringes.h"
#include "fringe/capture/v4l2_camera.h"
#include "fringe/capture/virtual_camera.h"
#include "fringe/capture/virtual_rig.h"
#include "fringe/core/clock.h"
#include "fringe/decode/decoder.h"
#include "fringe/decode/metric_decoder.h"
#include "fringe/decode/simd.h"
#include "fringe/io/depth_recorder.h"
#include "fringe/io/opencv_codecs.h"
#include "fringe/pipeline/pipeline.h"
#include "fringe/render/preview_window.h"

namespace fringe::tools {
namespace {

// What `fringe bench capture` measures; ranges in check().
struct CaptureBenchOptions {
  std::vector<std::pair<int, int>> sizes = {{640, 480}, {1280, 1024}, {1920, 1080}};
  int repeat = 101;  // timed runs per measurement (the median is printed)
  std::vector<std::string> check() const {
    std::vector<std::string> problems;
    checkRange(problems, "repeat", repeat, 3, 100000);
    return problems;
  }
};

}  // namespace

// The capture path's per-frame cost on the host, per format: what the camera backends do to a
// driver buffer before the pipeline has the frame. Zero-copy formats (packed GREY, Y16 with
// user-pointer buffers) cost nothing here: the driver writes into the pooled frame.
int benchCapture(int argc, char** argv) {
  ArgParser p(
      "bench capture", "[options]",
      "Times the V4L2/libcamera backends' per-frame work on a driver buffer, per format and\n"
      "size: Fringe's conversion into the pooled frame next to OpenCV's cvtColor for the same\n"
      "layout (the baseline) in the same run, and the memcpy a copying backend would do for\n"
      "mono formats (which Fringe streams zero-copy instead). Medians of --repeat runs, one\n"
      "thread.");
  CaptureBenchOptions o;
  bindSizes(p, o.sizes);
  p.bind("repeat", o.repeat, "N", "timed runs per measurement");
  if (const auto code = parseCommandLine(p, "bench capture", argc, argv, false)) return *code;
  if (auto problems = o.check(); !problems.empty())
    return reportFailure("bench", invalidArgument(joinProblems(problems)));
  struct Format {
    const char* name;
    uint32_t fourcc;
    int bytes_per_pixel_x2;  // bytes per pixel times two (NV12: 3 = 1.5 bytes)
    int opencv_code;         // cv::COLOR_* for the same job, or -1
  };
  const Format formats[] = {
      {"GREY", capture::fourccFromText("GREY"), 2, -1},
      {"Y16", capture::fourccFromText("Y16"), 4, -1},
      {"Y10", capture::fourccFromText("Y10"), 4, -1},
      {"YUYV", capture::fourccFromText("YUYV"), 4, cv::COLOR_YUV2GRAY_YUYV},
      {"NV12", capture::fourccFromText("NV12"), 3, cv::COLOR_YUV2GRAY_NV12},
      {"RGB3", capture::fourccFromText("RGB3"), 6, cv::COLOR_RGB2GRAY},
      {"MJPG", capture::fourccFromText("MJPG"), 0, -2},  // a JPEG of a fringe-like picture
  };
  auto median = [&](auto&& fn) {
    std::vector<double> t;
    for (int i = 0; i < o.repeat; ++i) {
      const auto start = std::chrono::steady_clock::now();
      fn();
      t.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
              .count());
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
  };
  for (const auto& [w, h] : o.sizes) {
    for (const Format& f : formats) {
      const int depth = capture::v4l2BitDepth(f.fourcc);
      std::size_t bytes = std::size_t(w) * std::size_t(h) * std::size_t(f.bytes_per_pixel_x2) / 2;
      std::vector<uint8_t> buffer(bytes);
      for (std::size_t i = 0; i < bytes; ++i) buffer[i] = uint8_t((i * 2654435761u) >> 24);
      if (f.opencv_code == -2) {
        // What a webcam sends: a JPEG (quality 90) of smooth fringes.
        cv::Mat picture(h, w, CV_8UC3);
        for (int y = 0; y < h; ++y)
          for (int x = 0; x < w; ++x)
            picture.at<cv::Vec3b>(y, x) = cv::Vec3b::all(uint8_t(127.5 + 100 * std::sin(x * 0.3)));
        auto encoded =
            io::codecs::imencode(".jpg", picture, buffer, {cv::IMWRITE_JPEG_QUALITY, 90});
        if (!encoded) return reportFailure("bench", encoded.status());
        bytes = buffer.size();
      }
      const int pitch =
          f.fourcc == capture::fourccFromText("NV12") ? w : w * f.bytes_per_pixel_x2 / 2;
      Frame frame = makeFrame(w, h, depth);
      Status status = Status::ok();
      const double fringe_ms = median([&] {
        status = capture::convertV4l2Buffer(f.fourcc, buffer.data(), bytes, w, h, pitch, frame);
      });
      if (!status.isOk()) return reportFailure("bench", status);
      const bool zero_copy = f.opencv_code == -1 && depth != 10;
      std::string baseline;
      if (f.opencv_code == -2) {
        const cv::Mat encoded(1, int(bytes), CV_8UC1, buffer.data());
        cv::Mat colour;
        // Through the codecs plugin: one indirect call more than cv::imdecode itself.
        const double cv_ms =
            median([&] { (void)io::codecs::imdecode(encoded, cv::IMREAD_COLOR, colour); });
        char b[96];
        std::snprintf(b, sizeof(b), "OpenCV imdecode to colour %7.3f ms", cv_ms);
        baseline = b;
      } else if (f.opencv_code >= 0) {
        const int rows = f.fourcc == capture::fourccFromText("NV12") ? h * 3 / 2 : h;
        const int type = f.fourcc == capture::fourccFromText("RGB3")   ? CV_8UC3
                         : f.fourcc == capture::fourccFromText("NV12") ? CV_8UC1
                                                                       : CV_8UC2;
        const cv::Mat src(rows, w, type, buffer.data());
        cv::Mat grey;
        const double cv_ms = median([&] { cv::cvtColor(src, grey, f.opencv_code); });
        char b[96];
        std::snprintf(b, sizeof(b), "OpenCV cvtColor %7.3f ms", cv_ms);
        baseline = b;
      } else {
        const double copy_ms = median([&] {
          std::memcpy(depth == 8 ? static_cast<void*>(frame.pixels8.data())
                                 : static_cast<void*>(frame.pixels16.data()),
                      buffer.data(), bytes);
        });
        char b[96];
        std::snprintf(b, sizeof(b), "a plain memcpy %7.3f ms", copy_ms);
        baseline = b;
      }
      std::printf("%4dx%-4d  %-4s  Fringe %7.3f ms/frame%s   %s\n", w, h, f.name, fringe_ms,
                  zero_copy ? " (0 with user-pointer buffers: zero copy)" : "", baseline.c_str());
      std::fflush(stdout);
    }
  }
  return 0;
}

}  // namespace fringe::tools
