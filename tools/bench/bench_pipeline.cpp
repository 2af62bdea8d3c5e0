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

// `fringe bench pipeline`: the live pipeline on the virtual rig at camera rate.
int benchPipeline(int argc, char** argv) {
  ArgParser p(
      "bench pipeline", "[options]",
      "Runs the virtual rig as a 60 fps camera (a head turning and nodding) through the real-time\n"
      "pipeline for a fixed number of frames at each size, and prints the sustained depth rate,\n"
      "drops by reason, decode time and camera-to-depth latency (p50/p99), and the heap\n"
      "allocations per frame after warm-up (every thread, counted by the fringe binary's\n"
      "operator new). The disk writer is off unless --write DIR (it measures the disk).");
  p.option("sizes", "LIST", "comma-separated WxH sizes", "1280x1024,1920x1080");
  p.option("frames", "N", "camera frames per size", "600");
  p.option("fps", "RATE", "camera frame rate", "60");
  p.option("workers", "N", "decode worker threads", "1");
  p.option("write", "DIR", "also write the depth sequence to DIR/WxH/");
  if (const auto code = parseCommandLine(p, "bench pipeline", argc, argv, false)) return *code;
  auto frames = p.getInt("frames", 600, 30, 1000000);
  auto fps = p.getDouble("fps", 60.0, 1.0, 100000.0);
  auto workers = p.getInt("workers", 1, 1, 16);
  for (const Status* s : {&frames.status(), &fps.status(), &workers.status()}) {
    if (!s->isOk()) return reportFailure("bench", *s);
  }
  auto parsed_sizes = parseSizes(p.get("sizes").value_or("1280x1024,1920x1080"));
  if (!parsed_sizes) return reportFailure("bench", parsed_sizes.status());
  const std::vector<std::pair<int, int>> sizes = *parsed_sizes;
  std::printf(
      "fringe bench pipeline: virtual rig camera at %.0f fps, %d frames per size, %d decode "
      "worker%s, %u cores, "
      "SIMD %s%s\n",
      *fps, *frames, *workers, *workers == 1 ? "" : "s", std::thread::hardware_concurrency(),
      decode::activeSimdTarget().c_str(),
      p.has("write") ? ", writing to disk" : ", no disk writer");
  for (const auto& [w, h] : sizes) {
    const std::string size = std::to_string(w) + "x" + std::to_string(h);
    auto bench = benchCamera(w, h, *fps, 30, uint64_t(*frames));
    if (!bench) return reportFailure("bench", bench.status());
    const decode::RigCalibration& rig = bench->rig;
    pipeline::PipelineOptions options = bench->options;
    options.workers = *workers;
    if (p.has("write"))
      options.output_dir = (std::filesystem::path(*p.get("write")) / size).string();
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
        "%-10s pipeline  depth %6.1f fps  frames %llu -> %llu  drops %llu (ring %llu, pool %llu, "
        "decode %llu)  "
        "restarts %llu  decode p50 %.2f p99 %.2f ms  latency p50 %.2f p99 %.2f ms  "
        "allocations/frame %.2f%s\n",
        size.c_str(), t.seconds > 0 ? double(t.depth_frames) / t.seconds : 0.0,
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
      "are DEPTH,IMAGES (zstd|lz4|none); the first is the default the recorder uses.");
  p.option("sizes", "LIST", "comma-separated WxH sizes", "1280x1024,1920x1080");
  p.option("frames", "N", "frames recorded per configuration", "600");
  p.option("fps", "RATE", "frame rate fed to the recorder", "60");
  p.option("compressions", "LIST", "DEPTH,IMAGES pairs separated by '/'",
           "zstd,lz4/lz4,lz4/zstd,zstd/none,none");
  p.flag("u16", "also time 16-bit depth (16UC1, 0.1 mm) with the default compression");
  p.option("dir", "DIR", "where the recordings are written", "./fringe-bench-record");
  p.flag("keep", "keep the recordings");
  if (const auto code = parseCommandLine(p, "bench record", argc, argv, false)) return *code;
  auto frames = p.getInt("frames", 600, 30, 1000000);
  auto fps = p.getDouble("fps", 60.0, 1.0, 10000.0);
  for (const Status* s : {&frames.status(), &fps.status()}) {
    if (!s->isOk()) return reportFailure("bench", *s);
  }
  auto parsed_sizes = parseSizes(p.get("sizes").value_or("1280x1024,1920x1080"));
  if (!parsed_sizes) return reportFailure("bench", parsed_sizes.status());
  const std::vector<std::pair<int, int>> sizes = *parsed_sizes;
  struct Config {
    std::string name;
    io::mcap::Compression depth, images;
    bool u16 = false;
  };
  std::vector<Config> configs;
  {
    std::stringstream in(p.get("compressions").value_or("zstd,lz4/lz4,lz4/zstd,zstd/none,none"));
    std::string item;
    while (std::getline(in, item, '/')) {
      Config c;
      c.name = item;
      const std::size_t comma = item.find(',');
      if (comma == std::string::npos ||
          !io::mcap::parseCompression(item.substr(0, comma), c.depth) ||
          !io::mcap::parseCompression(item.substr(comma + 1), c.images))
        return reportFailure("bench",
                             invalidArgument("--compressions: '" + item + "' is not DEPTH,IMAGES"));
      configs.push_back(c);
    }
    if (p.has("u16") && !configs.empty())
      configs.push_back(
          {configs.front().name + " u16", configs.front().depth, configs.front().images, true});
  }
  const std::filesystem::path dir(p.get("dir").value_or("./fringe-bench-record"));
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec)
    return reportFailure("bench", ioError("cannot create " + dir.string() + ": " + ec.message()));
  std::printf(
      "fringe bench record: %d frames per configuration at %.0f fps, depth (32FC1 m) + confidence "
      "(32FC1) + "
      "texture (mono8) + camera info, one frame per chunk pair, fdatasync every 15 frames, to %s, "
      "%u cores\n",
      *frames, *fps, dir.string().c_str(), std::thread::hardware_concurrency());
  for (const auto& [w, h] : sizes) {
    const std::string size = std::to_string(w) + "x" + std::to_string(h);
    auto source = renderedDepthFrames(w, h, 30);
    if (!source) return reportFailure("bench", source.status());
    const decode::RigCalibration rig = decode::defaultVirtualRig(w, h);
    for (const Config& config : configs) {
      io::RecorderOptions r;
      r.path = (dir / ("bench-" + size + ".mcap")).string();
      r.width = w;
      r.height = h;
      r.policy = QueuePolicy::kDropOldest;
      r.queue_frames = 8;
      r.depth_compression = config.depth;
      r.image_compression = config.images;
      if (config.u16) {
        r.depth_encoding = io::DepthEncoding::kUint16;
        r.depth_scale_mm = 0.1;
      }
      r.has_camera = true;
      r.camera = rig.camera;
      auto recorder = io::DepthRecorder::start(r);
      if (!recorder) return reportFailure("bench", recorder.status());
      decode::DepthFramePool pool(r.queue_frames + 4,
                                  [&](std::size_t) { return decode::makeDepthFrame(w, h); });
      const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(1.0 / *fps));
      const auto start = std::chrono::steady_clock::now();
      uint64_t no_buffer = 0;
      for (int i = 0; i < *frames; ++i) {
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
          *frames, static_cast<unsigned long long>(st.dropped_queue_full),
          static_cast<unsigned long long>(no_buffer), st.closed_cleanly ? "" : "  NOT CLOSED",
          st.error.empty() ? "" : ("  error: " + st.error).c_str());
      std::fflush(stdout);
      if (!p.has("keep")) std::filesystem::remove(r.path, ec);
    }
  }
  if (!p.has("keep")) std::filesystem::remove(dir, ec);  // only when empty
  return 0;
}

}  // namespace fringe::tools
