// `fringe bench preview`: the live preview's frame time under Xvfb + Mesa.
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

// What `fringe bench preview` times; ranges in check().
struct PreviewBenchOptions {
  std::vector<std::pair<int, int>> sizes = {{640, 480}, {1280, 1024}, {1920, 1080}};
  int frames = 120;           // preview frames timed per size
  int pipeline_frames = 300;  // camera frames per pipeline run
  std::vector<std::string> check() const {
    std::vector<std::string> problems;
    checkRange(problems, "frames", frames, 10, 100000);
    checkRange(problems, "pipeline-frames", pipeline_frames, 30, 100000);
    return problems;
  }
};

}  // namespace

// `fringe bench preview`: the preview's frame time on this machine's OpenGL (llvmpipe here),
// and what it costs the pipeline: the demo's depth rate with and without it, same process.
int benchPreview(int argc, char** argv) {
  ArgParser p(
      "bench preview", "[options]",
      "Times the live preview (upload of the decimated cloud + draw + swap) on depth frames of\n"
      "the virtual rig's moving head at each size, with the default decimation, in an off-screen\n"
      "window of the size the preview would open; then runs the virtual rig through the pipeline\n"
      "at 60 fps with the preview drawing on the main thread and without it, and prints the depth\n"
      "rate and drops of both. Needs a display (xvfb-run works: Mesa llvmpipe).");
  PreviewBenchOptions o;
  bindSizes(p, o.sizes);
  p.bind("frames", o.frames, "N", "preview frames timed per size");
  p.bind("pipeline-frames", o.pipeline_frames, "N", "camera frames per pipeline run");
  if (const auto code = parseCommandLine(p, "bench preview", argc, argv, false)) return *code;
  if (auto problems = o.check(); !problems.empty())
    return reportFailure("bench", invalidArgument(joinProblems(problems)));
  if (!render::displayAvailable())
    return reportFailure("bench", ioError("no display: run it under xvfb-run or on a desktop"));
  std::printf("fringe bench preview: %d preview frames per size, default decimation, %u cores\n",
              o.frames, std::thread::hardware_concurrency());
  for (const auto& [w, h] : o.sizes) {
    const std::string size = std::to_string(w) + "x" + std::to_string(h);
    const decode::RigCalibration rig = decode::defaultVirtualRig(w, h);
    auto source = renderedDepthFrames(w, h, 30);
    if (!source) return reportFailure("bench", source.status());
    render::PreviewOptions options;
    options.visible = false;
    options.z_min_mm = 680;
    options.z_max_mm = 920;
    auto window = render::PreviewWindow::open(rig.camera, options);
    if (!window) return reportFailure("bench", window.status());
    decode::DepthFramePool pool(4, [&](std::size_t) { return decode::makeDepthFrame(w, h); });
    std::vector<double> ms;
    for (int i = 0; i < o.frames; ++i) {
      auto handle = pool.acquire();
      decode::DepthFrame& f = **handle;
      const decode::DepthFrame& from = (*source)[std::size_t(i) % source->size()];
      std::copy(from.depth.data(), from.depth.data() + from.depth.pixelCount(), f.depth.data());
      std::copy(from.texture.data(), from.texture.data() + from.texture.pixelCount(),
                f.texture.data());
      f.sequence = uint64_t(i);
      (*window)->show(std::move(*handle).share(), {"bench"});
      ms.push_back((*window)->stats().last_frame_ms);
    }
    std::sort(ms.begin(), ms.end());
    std::printf(
        "%-10s preview  frame p50 %6.2f ms  p99 %6.2f ms  (%5.1f fps)  %llu points drawn "
        "(decimation: every %s)\n",
        size.c_str(), ms[ms.size() / 2], ms[ms.size() * 99 / 100], 1000.0 / ms[ms.size() / 2],
        static_cast<unsigned long long>((*window)->stats().points),
        std::to_string(int(std::ceil(std::sqrt(double(w) * h / 150000.0)))).c_str());
    window->reset();
    // The pipeline's cost: the same camera run with and without the preview on the main thread.
    for (const bool with_preview : {false, true}) {
      auto bench = benchCamera(w, h, 60.0, 30, uint64_t(o.pipeline_frames));
      if (!bench) return reportFailure("bench", bench.status());
      auto pipe = pipeline::Pipeline::create(std::move(bench->camera), rig, bench->options);
      if (!pipe) return reportFailure("bench", pipe.status());
      std::unique_ptr<render::PreviewWindow> preview;
      if (with_preview) {
        auto opened = render::PreviewWindow::open(rig.camera, options);
        if (!opened) return reportFailure("bench", opened.status());
        preview = std::move(opened.value());
      }
      (*pipe)->start();
      while (!(*pipe)->finished()) {
        if (preview) {
          preview->show((*pipe)->latest(), {"bench"});
          std::this_thread::sleep_for(std::chrono::milliseconds(8));
        } else {
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
      }
      const auto t = (*pipe)->stop();
      const uint64_t drops =
          t.ring_full + t.pool_exhausted + t.decode_failed + t.depth_pool_exhausted;
      std::printf("%-10s pipeline %-15s depth %5.1f fps  drops %llu  latency p99 %.2f ms%s\n",
                  size.c_str(), with_preview ? "with preview" : "without preview",
                  t.seconds > 0 ? double(t.depth_frames) / t.seconds : 0.0,
                  static_cast<unsigned long long>(drops), t.latency_p99_ms,
                  preview ? ("  (preview drew " + std::to_string(preview->stats().drawn) +
                             ", skipped " + std::to_string(preview->stats().skipped) + ")")
                                .c_str()
                          : "");
      std::fflush(stdout);
    }
  }
  return 0;
}

}  // namespace fringe::tools
