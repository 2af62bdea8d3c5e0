// See bench_support.h.
#include "bench_support.h"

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
#include "allocation_counter.h"
#include "baselines.h"
#include "bench_stats.h"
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

Result<std::vector<std::pair<int, int>>> parseSizes(const std::string& list) {
  std::vector<std::pair<int, int>> sizes;
  std::stringstream in(list);
  std::string item;
  while (std::getline(in, item, ',')) {
    auto size = parseSize(item);
    if (!size) return size.status();
    sizes.push_back(*size);
  }
  return sizes;
}

void bindSizes(ArgParser& p, std::vector<std::pair<int, int>>& sizes) {
  std::string shown;
  for (const auto& [w, h] : sizes)
    shown += (shown.empty() ? "" : ",") + std::to_string(w) + "x" + std::to_string(h);
  p.bindWith("sizes", "LIST", "comma-separated WxH sizes", shown,
             [&sizes](const std::string& text) {
               auto parsed = parseSizes(text);
               if (!parsed) return invalidArgument("--sizes: " + parsed.status().message());
               sizes = std::move(parsed.value());
               return Status::ok();
             });
}

Result<BenchCamera> benchCamera(int w, int h, double fps, int loop_frames, uint64_t frame_limit,
                                decode::AbsoluteMethod method) {
  BenchCamera b;
  b.rig = decode::defaultVirtualRig(w, h);
  auto scene = capture::parseSceneSpec("head at=0,0,800 sway=4,12,0 period=30");
  if (!scene) return scene.status();
  capture::PhotometricOptions photometric;
  photometric.exposure = 0.6;
  decode::PatternSetSpec spec;
  spec.method = method;
  spec.projector_width = b.rig.projector.width;
  spec.projector_height = b.rig.projector.height;
  const double z_min = 680.0, z_max = 920.0;
  spec.period = pipeline::livePeriod(b.rig, method, spec.orientation, z_min, z_max);
  spec.marker_spacing = pipeline::liveMarkerSpacing(b.rig, spec, z_min, z_max);
  spec.marker_families = pipeline::liveMarkerFamilies(spec);
  auto patterns = decode::generatePatternSet(spec);
  if (!patterns) return patterns.status();
  capture::VirtualCameraOptions camera_options;
  camera_options.fps = fps;
  camera_options.loop_frames = loop_frames;
  camera_options.frame_limit = frame_limit;
  auto camera = capture::VirtualCamera::create(b.rig, *scene, photometric,
                                               std::move(patterns.value()), camera_options);
  if (!camera) return camera.status();
  b.camera = std::move(camera.value());
  b.options.decode.patterns = spec;
  b.options.decode.z_min = z_min;
  b.options.decode.z_max = z_max;
  return b;
}

// Depth frames of the virtual rig's moving head at w x h, decoded by the real pipeline: what
// the recorder is fed in `bench record` (real depth compresses like real depth, noise and all).
Result<std::vector<decode::DepthFrame>> renderedDepthFrames(int w, int h, int count) {
  // As fast as it renders: this is set-up, not the measurement.
  auto bench = benchCamera(w, h, 10000.0, count + 2, uint64_t(count + 2));
  if (!bench) return bench.status();
  pipeline::PipelineOptions options = bench->options;
  std::vector<decode::DepthFrame> frames;
  std::mutex mutex;
  options.on_depth = [&](const decode::SharedDepthFrame& f) {
    std::lock_guard<std::mutex> lock(mutex);
    decode::DepthFrame copy = decode::makeDepthFrame(w, h);
    std::copy(f->depth.data(), f->depth.data() + f->depth.pixelCount(), copy.depth.data());
    std::copy(f->confidence.data(), f->confidence.data() + f->confidence.pixelCount(),
              copy.confidence.data());
    std::copy(f->texture.data(), f->texture.data() + f->texture.pixelCount(), copy.texture.data());
    std::copy(f->cloud.begin(), f->cloud.begin() + std::ptrdiff_t(f->points), copy.cloud.begin());
    copy.points = f->points;
    frames.push_back(std::move(copy));
  };
  auto pipe = pipeline::Pipeline::create(std::move(bench->camera), bench->rig, options);
  if (!pipe) return pipe.status();
  (*pipe)->start();
  while (!(*pipe)->finished()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  (*pipe)->stop();
  if (frames.empty())
    return Status(ErrorCode::kInternal, "the virtual rig produced no depth frames");
  return frames;
}

}  // namespace fringe::tools
