// `fringe bench pipeline` (the live pipeline on the virtual rig at camera rate) and `fringe bench
// record` (the MCAP recorder's throughput).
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

// What `fringe bench pipeline` runs; ranges in check().
struct PipelineBenchOptions {
  std::vector<std::pair<int, int>> sizes = {{1280, 1024}, {1920, 1080}};
  int frames = 600;       // camera frames per size
  double fps = 60.0;      // camera frame rate
  int workers = 1;        // decode worker threads
  std::string write_dir;  // with --write: the depth sequence goes to write_dir/WxH/
  // Measured one after the other in the same run, the live default first.
  std::vector<decode::AbsoluteMethod> methods = {decode::AbsoluteMethod::kTracked,
                                                 decode::AbsoluteMethod::kGeometric,
                                                 decode::AbsoluteMethod::kMarker};
  std::vector<std::string> check() const {
    std::vector<std::string> problems;
    checkRange(problems, "frames", frames, 30, 1000000);
    checkRange(problems, "fps", fps, 1.0, 100000.0);
    checkRange(problems, "workers", workers, 1, 16);
    return problems;
  }
};

// The compression pairs of `fringe bench record --compressions`: "DEPTH,IMAGES/DEPTH,IMAGES...".
struct RecordConfig {
  std::string name;
  io::mcap::Compression depth, images;
  bool u16 = false;
  bool points = false;  // also /fringe/points (record --record-points)
  io::mcap::Compression points_compression = io::RecorderOptions{}.points_compression;
};

Result<std::vector<RecordConfig>> parseRecordConfigs(const std::string& list) {
  std::vector<RecordConfig> configs;
  std::stringstream in(list);
  std::string item;
  while (std::getline(in, item, '/')) {
    RecordConfig c;
    c.name = item;
    const std::size_t comma = item.find(',');
    if (comma == std::string::npos || !io::mcap::parseCompression(item.substr(0, comma), c.depth) ||
        !io::mcap::parseCompression(item.substr(comma + 1), c.images))
      return invalidArgument("--compressions: '" + item + "' is not DEPTH,IMAGES");
    configs.push_back(c);
  }
  return configs;
}

// What `fringe bench record` feeds the recorder; ranges in check().
struct RecordBenchOptions {
  std::vector<std::pair<int, int>> sizes = {{1280, 1024}, {1920, 1080}};
  int frames = 600;   // frames recorded per configuration
  double fps = 60.0;  // frame rate fed to the recorder
  std::string compressions = "zstd,lz4/lz4,lz4/zstd,zstd/none,none";  // the first: the default
  bool u16 = false;
  bool points = false;
  std::string dir = "./fringe-bench-record";
  bool keep = false;
  std::vector<std::string> check() const {
    std::vector<std::string> problems;
    checkRange(problems, "frames", frames, 30, 1000000);
    checkRange(problems, "fps", fps, 1.0, 10000.0);
    if (auto configs = parseRecordConfigs(compressions); !configs)
      problems.push_back(configs.status().message());
    return problems;
  }
};

}  // namespace

// `fringe bench pipeline`: the live pipeline on the virtual rig at camera rate.
int benchPipeline(int argc, char** argv) {
  ArgParser p(
      "bench pipeline", "[options]",
      "Runs the virtual rig as a 60 fps camera (a head turning and nodding) through the real-time\n"
      "pipeline for a fixed number of frames at each size, and prints the sustained depth rate,\n"
      "drops by reason, decode time and camera-to-depth latency (p50/p99), and the heap\n"
      "allocations per frame after warm-up (every thread, counted by the fringe binary's\n"
      "operator new). The disk writer is off unless --write DIR (it measures the disk).");
  PipelineBenchOptions o;
  bindSizes(p, o.sizes);
  p.bind("frames", o.frames, "N", "camera frames per size");
  p.bind("fps", o.fps, "RATE", "camera frame rate");
  p.bind("workers", o.workers, "N", "decode worker threads");
  p.bind("write", o.write_dir, "DIR", "also write the depth sequence to DIR/WxH/");
  p.bindWith("methods", "LIST", "comma-separated live methods, measured one after the other",
             "tracked,geometric,marker", [&o](const std::string& text) {
               o.methods.clear();
               std::size_t begin = 0;
               while (begin <= text.size()) {
                 const std::size_t end = std::min(text.find(',', begin), text.size());
                 const std::string name = text.substr(begin, end - begin);
                 const auto method = decode::parseAbsoluteMethod(name);
                 if (!method || !(*method == decode::AbsoluteMethod::kGeometric ||
                                  decode::hasMarker(*method)))
                   return invalidArgument("--methods: '" + name +
                                          "' is not a live method (tracked, geometric, marker)");
                 o.methods.push_back(*method);
                 begin = end + 1;
               }
               return Status::ok();
             });
  if (const auto code = parseCommandLine(p, "bench pipeline", argc, argv, false)) return *code;
  if (auto problems = o.check(); !problems.empty())
    return reportFailure("bench", invalidArgument(joinProblems(problems)));
  const bool write = p.has("write");
  std::printf(
      "fringe bench pipeline: virtual rig camera at %.0f fps, %d frames per size, %d decode "
      "worker%s, %u cores, "
      "SIMD %s%s\n",
      o.fps, o.frames, o.workers, o.workers == 1 ? "" : "s", std::thread::hardware_concurrency(),
      decode::activeSimdTarget().c_str(), write ? ", writing to disk" : ", no disk writer");
  for (const auto& [w, h] : o.sizes) {
   for (const decode::AbsoluteMethod method : o.methods) {
    const std::string size = std::to_string(w) + "x" + std::to_string(h);
    auto bench = benchCamera(w, h, o.fps, 30, uint64_t(o.frames), method);
    if (!bench) return reportFailure("bench", bench.status());
    const decode::RigCalibration& rig = bench->rig;
    pipeline::PipelineOptions options = bench->options;
    options.workers = o.workers;
    if (write) options.output_dir = (std::filesystem::path(o.write_dir) / size).string();
    // Heap allocations in steady state: counted from the 60th depth frame to the last.
    std::atomic<uint64_t> depth_seen{0}, allocations_at_warm{0}, allocations_at_end{0},
        frames_counted{0};
    options.on_depth = [&](const decode::SharedDepthFrame&) {
      const uint64_t n = depth_seen.fetch_add(1) + 1;
      if (n == 60) allocations_at_warm.store(bench::heapAllocations());
      if (n > 60) {
        allocations_at_end.store(bench::heapAllocations());
        frames_counted.store(n - 60);
      }
    };
    auto pipe = pipeline::Pipeline::create(std::move(bench->camera), rig, options);
    if (!pipe) return reportFailure("bench", pipe.status());
    (*pipe)->start();
    while (!(*pipe)->finished()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const auto t = (*pipe)->stop();
    const double per_frame = frames_counted.load()
                                 ? double(allocations_at_end.load() - allocations_at_warm.load()) /
                                       double(frames_counted.load())
                                 : 0.0;
    const uint64_t drops =
        t.ring_full + t.pool_exhausted + t.decode_failed + t.depth_pool_exhausted;
    std::printf(
        "%-10s %-9s  depth %6.1f fps  frames %llu -> %llu  drops %llu (ring %llu, pool %llu, "
        "decode %llu)  "
        "restarts %llu  decode p50 %.2f p99 %.2f ms  latency p50 %.2f p99 %.2f ms  "
        "allocations/frame %.2f%s\n",
        size.c_str(), decode::toString(method), t.seconds > 0 ? double(t.depth_frames) / t.seconds : 0.0,
        static_cast<unsigned long long>(t.source_frames),
        static_cast<unsigned long long>(t.depth_frames), static_cast<unsigned long long>(drops),
        static_cast<unsigned long long>(t.ring_full),
        static_cast<unsigned long long>(t.pool_exhausted),
        static_cast<unsigned long long>(t.decode_failed),
        static_cast<unsigned long long>(t.window.restarts_gap + t.window.restarts_pattern),
        t.decode_p50_ms, t.decode_p99_ms, t.latency_p50_ms, t.latency_p99_ms, per_frame,
        t.has_writer ? ("  written " + std::to_string(t.writer.written) + " dropped " +
                        std::to_string(t.writer.dropped_queue_full))
                           .c_str()
                     : "");
    std::fflush(stdout);
   }
  }
  return 0;
}

// `fringe bench record`: the recorder's sustained write rate at camera rate, to this disk.
int benchRecord(int argc, char** argv) {
  ArgParser p(
      "bench record", "[options]",
      "Feeds the MCAP recorder depth + confidence + texture frames (the virtual rig's moving "
      "head,\n"
      "decoded by the pipeline beforehand) at 60 fps, as the live pipeline does (drop-oldest "
      "queue),\n"
      "and prints per size and compression: the write rate (MB/s), the file size per frame, the\n"
      "writer thread's CPU per frame and as a share of one core, and frames dropped because the\n"
      "disk fell behind. Files go to --dir (removed afterwards unless --keep). Compression pairs\n"
      "are DEPTH,IMAGES (zstd|lz4|none); the first is the default the recorder uses; --points adds\n"
      "the point cloud of every frame to it.");
  RecordBenchOptions o;
  bindSizes(p, o.sizes);
  p.bind("frames", o.frames, "N", "frames recorded per configuration");
  p.bind("fps", o.fps, "RATE", "frame rate fed to the recorder");
  p.bind("compressions", o.compressions, "LIST", "DEPTH,IMAGES pairs separated by '/'");
  p.bindFlag("u16", o.u16, "also time 16-bit depth (16UC1, 0.1 mm) with the default compression");
  p.bindFlag("points", o.points,
             "also time the default compression with the point cloud of every frame (/fringe/points, "
             "as record --record-points)");
  p.bind("dir", o.dir, "DIR", "where the recordings are written");
  p.bindFlag("keep", o.keep, "keep the recordings");
  if (const auto code = parseCommandLine(p, "bench record", argc, argv, false)) return *code;
  if (auto problems = o.check(); !problems.empty())
    return reportFailure("bench", invalidArgument(joinProblems(problems)));
  std::vector<RecordConfig> configs = *parseRecordConfigs(o.compressions);  // check()ed
  if (o.u16 && !configs.empty())
    configs.push_back(
        {configs.front().name + " u16", configs.front().depth, configs.front().images, true});
  if (o.points && !configs.empty()) {
    // The recorder's default for the cloud's own chunk, and zstd beside it for comparison.
    const RecordConfig d = configs.front();  // a copy: push_back below reallocates
    const io::mcap::Compression fallback = io::RecorderOptions{}.points_compression;
    const io::mcap::Compression other =
        fallback == io::mcap::Compression::kZstd ? io::mcap::Compression::kNone : io::mcap::Compression::kZstd;
    auto label = [](io::mcap::Compression c) {
      return c == io::mcap::Compression::kNone ? std::string("none") : io::mcap::toString(c);
    };
    configs.push_back({d.name + "," + label(fallback) + " +points", d.depth, d.images, false, true, fallback});
    configs.push_back({d.name + "," + label(other) + " +points", d.depth, d.images, false, true, other});
  }
  const std::filesystem::path dir(o.dir);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec)
    return reportFailure("bench", ioError("cannot create " + dir.string() + ": " + ec.message()));
  std::printf(
      "fringe bench record: %d frames per configuration at %.0f fps, depth (32FC1 m) + confidence "
      "(32FC1) + "
      "texture (mono8) + camera info, chunks per frame (depth, cloud, images), fdatasync every 15 frames in the background, to %s, "
      "%u cores\n",
      o.frames, o.fps, dir.string().c_str(), std::thread::hardware_concurrency());
  for (const auto& [w, h] : o.sizes) {
    const std::string size = std::to_string(w) + "x" + std::to_string(h);
    auto source = renderedDepthFrames(w, h, 30);
    if (!source) return reportFailure("bench", source.status());
    const decode::RigCalibration rig = decode::defaultVirtualRig(w, h);
    for (const RecordConfig& config : configs) {
      io::RecorderOptions r;
      r.path = (dir / ("bench-" + size + ".mcap")).string();
      r.width = w;
      r.height = h;
      r.policy = QueuePolicy::kDropOldest;
      r.queue_frames = 8;
      r.depth_compression = config.depth;
      r.image_compression = config.images;
      r.points_compression = config.points_compression;
      if (config.u16) {
        r.depth_encoding = io::DepthEncoding::kUint16;
        r.depth_scale_mm = 0.1;
      }
      r.has_camera = true;
      r.camera = rig.camera;
      r.point_cloud = config.points;
      auto recorder = io::DepthRecorder::start(r);
      if (!recorder) return reportFailure("bench", recorder.status());
      decode::DepthFramePool pool(r.queue_frames + 4,
                                  [&](std::size_t) { return decode::makeDepthFrame(w, h); });
      const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(1.0 / o.fps));
      const auto start = std::chrono::steady_clock::now();
      uint64_t no_buffer = 0;
      for (int i = 0; i < o.frames; ++i) {
        std::this_thread::sleep_until(start + i * period);
        auto handle = pool.acquire();
        if (!handle) {  // every buffer is queued or being written: the frame is lost here
          ++no_buffer;
          continue;
        }
        const decode::DepthFrame& from = (*source)[std::size_t(i) % source->size()];
        decode::DepthFrame& f = **handle;
        std::copy(from.depth.data(), from.depth.data() + from.depth.pixelCount(), f.depth.data());
        std::copy(from.confidence.data(), from.confidence.data() + from.confidence.pixelCount(),
                  f.confidence.data());
        std::copy(from.texture.data(), from.texture.data() + from.texture.pixelCount(),
                  f.texture.data());
        if (config.points) {
          std::copy(from.cloud.begin(), from.cloud.begin() + std::ptrdiff_t(from.points), f.cloud.begin());
          f.points = from.points;
        }
        f.sequence = uint64_t(i);
        f.captured = monotonicNow();
        (*recorder)->submit(std::move(*handle).share());
      }
      const io::RecorderStats st = (*recorder)->finish("bench done", "{}");
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double recorded = double(std::max<uint64_t>(st.recorded, 1));
      std::printf(
          "%-10s record %-12s %7.1f MB/s  %6.2f MB/frame  writer CPU %6.2f ms/frame (%5.1f%% of a "
          "core)  "
          "recorded %llu of %d  dropped %llu (disk behind) + %llu (no buffer)%s%s\n",
          size.c_str(), config.name.c_str(), double(st.bytes) / 1e6 / seconds,
          double(st.bytes) / 1e6 / recorded, 1000.0 * st.writer_cpu_seconds / recorded,
          100.0 * st.writer_cpu_seconds / seconds, static_cast<unsigned long long>(st.recorded),
          o.frames, static_cast<unsigned long long>(st.dropped_queue_full),
          static_cast<unsigned long long>(no_buffer), st.closed_cleanly ? "" : "  NOT CLOSED",
          st.error.empty() ? "" : ("  error: " + st.error).c_str());
      std::fflush(stdout);
      if (!o.keep) std::filesystem::remove(r.path, ec);
    }
  }
  if (!o.keep) std::filesystem::remove(dir, ec);  // only when empty
  return 0;
}

}  // namespace fringe::tools
