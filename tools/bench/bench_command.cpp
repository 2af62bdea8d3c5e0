// `fringe bench decode`: per-stage timings of Fringe's decoder on synthetic captures, with the
// seed's algorithm and OpenCV contrib's structured_light in the same run, on one core.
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
#include "fringe/render/preview_window.h"
#include "fringe/pipeline/pipeline.h"

namespace fringe::tools {
namespace {

struct Row {
  std::string size, method;
  std::map<std::string, double> stages;  // ms, medians
  double total_ms = 0.0;
  std::string note;
};

void printRow(const Row& r, bool json) {
  if (json) {
    nlohmann::json j = {{"bench", "decode"},
                        {"size", r.size},
                        {"method", r.method},
                        {"total_ms", r.total_ms},
                        {"fps", r.total_ms > 0 ? 1000.0 / r.total_ms : 0.0}};
    for (const auto& [k, v] : r.stages) j[k + "_ms"] = v;
    if (!r.note.empty()) j["note"] = r.note;
    std::printf("%s\n", j.dump().c_str());
    return;
  }
  std::ostringstream stages;
  stages.setf(std::ios::fixed);
  stages.precision(2);
  for (const auto& [k, v] : r.stages) stages << k << " " << v << "  ";
  if (r.total_ms > 0 || !r.stages.empty()) {
    if (r.total_ms > 0) {
      std::printf("%-10s %-16s total %9.2f ms %9.1f fps   %s%s\n", r.size.c_str(), r.method.c_str(),
                  r.total_ms, 1000.0 / r.total_ms, stages.str().c_str(), r.note.c_str());
    } else {
      std::printf("%-10s %-16s %s%s\n", r.size.c_str(), r.method.c_str(), stages.str().c_str(),
                  r.note.c_str());
    }
  } else {
    std::printf("%-10s %-16s %s\n", r.size.c_str(), r.method.c_str(), r.note.c_str());
  }
  std::fflush(stdout);
}

Row timeFringe(const std::string& size, const char* name, const capture::SyntheticCapture& cap,
               decode::UnwrapMode mode, int repeats) {
  decode::DecodeOptions options;
  options.unwrap.mode = mode;
  options.orientation = decode::FringeOrientation::kVertical;  // as a live pipeline is configured
  options.direction = decode::ShiftDirection::kForward;
  decode::ThreePhaseDecoder decoder(options);
  const decode::FrameTriplet<uint8_t> frames = {cap.frames8[0].cview(), cap.frames8[1].cview(),
                                                cap.frames8[2].cview()};
  std::map<std::string, std::vector<double>> samples;
  std::vector<double> totals;
  for (int i = 0; i < repeats + 1; ++i) {
    Stopwatch sw;
    const Status status = decoder.decode(frames);
    const double total = sw.elapsedMs();
    if (!status.isOk()) return {size, name, {}, 0.0, "failed: " + status.message()};
    if (i == 0) continue;  // the first call sizes the buffers
    const auto& t = decoder.result().timings;
    samples["wrap"].push_back(t.wrap_ms);
    samples["analyse"].push_back(t.analyse_ms);
    if (mode == decode::UnwrapMode::kQuality) samples["rank"].push_back(t.quality_ms);
    samples["unwrap"].push_back(t.unwrap_ms);
    samples["depth+cloud"].push_back(t.depth_ms);
    totals.push_back(total);
  }
  Row r{size, name, {}, median(totals), ""};
  for (auto& [k, v] : samples) r.stages[k] = median(v);
  std::ostringstream note;
  note << "points " << decoder.result().cloud_size;
  r.note = note.str();
  return r;
}

// Calibrated decoding of each absolute method's set, rendered by the virtual rig on one smooth
// surface every method can decode (a 0.8 m sphere filling the view, 0.95-1.35 m); the
// geometric method gets the finest period that covers that window.
Status benchMetric(const std::string& size, int w, int h, int repeats, bool json) {
  const decode::RigCalibration rig = decode::defaultVirtualRig(w, h);
  auto scene = capture::parseSceneSpec("sphere r=400 at=0,0,1350 albedo=0.9");
  if (!scene) return scene.status();
  capture::PhotometricOptions photometric;
  photometric.exposure = 0.6;
  auto made = capture::VirtualRig::create(rig, *scene, photometric);
  if (!made) return made.status();
  const double z_min = 920.0, z_max = 1380.0;
  const double geometric_period = std::ceil(
      1.05 * decode::geometricPeriodFor(rig, decode::FringeOrientation::kVertical, z_min, z_max));
  for (decode::AbsoluteMethod method :
       {decode::AbsoluteMethod::kGeometric, decode::AbsoluteMethod::kMarker,
        decode::AbsoluteMethod::kGrayCode, decode::AbsoluteMethod::kMultiFrequency}) {
    decode::MetricDecodeOptions options;
    options.patterns.method = method;
    options.patterns.period =
        method == decode::AbsoluteMethod::kGeometric ? geometric_period : 20.0;
    options.z_min = z_min;
    options.z_max = z_max;
    decode::MetricDecoder decoder;
    Stopwatch prepare_timer;
    FRINGE_RETURN_IF_ERROR(decoder.prepare(rig, options));
    const double prepare_ms = prepare_timer.elapsedMs();
    auto patterns = decode::generatePatternSet(decoder.options().patterns);
    if (!patterns) return patterns.status();
    std::vector<Image<uint8_t>> frames;
    for (const auto& pattern : *patterns) {
      frames.emplace_back(w, h);
      FRINGE_RETURN_IF_ERROR((*made)->render(0, pattern.cview(), frames.back().view()));
    }
    std::vector<ImageView<const uint8_t>> views;
    for (const auto& f : frames) views.push_back(f.cview());
    std::map<std::string, std::vector<double>> samples;
    std::vector<double> totals;
    for (int i = 0; i < repeats + 1; ++i) {
      Stopwatch sw;
      FRINGE_RETURN_IF_ERROR(decoder.decode(views));
      const double total = sw.elapsedMs();
      if (i == 0) continue;
      const auto& t = decoder.result().timings;
      samples["wrap"].push_back(t.wrap_ms);
      if (method == decode::AbsoluteMethod::kGeometric) {
        samples["depth+cloud"].push_back(t.triangulate_ms);
      } else {
        samples["order"].push_back(t.order_ms);
        samples["triangulate"].push_back(t.triangulate_ms);
        samples["cloud"].push_back(t.cloud_ms);
      }
      totals.push_back(total);
    }
    Row r{size, std::string("metric-") + decode::toString(method), {}, median(totals), ""};
    for (auto& [k, v] : samples) r.stages[k] = median(v);
    std::ostringstream note;
    note << "frames " << frames.size() << "  period " << options.patterns.period << "  points "
         << decoder.result().cloud_size;
    note.setf(std::ios::fixed);
    note.precision(0);
    note << "  (prepare " << prepare_ms << " ms)";
    r.note = note.str();
    printRow(r, json);
  }
  return Status::ok();
}

// "WxH,WxH,...".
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

// The benchmarks' camera: the virtual rig's head turning and nodding at 800 mm in front of a
// w x h camera, paced at `fps`, showing the geometric three-frame set decoded in 680..920 mm.
struct BenchCamera {
  decode::RigCalibration rig;
  pipeline::PipelineOptions options;  // decode settings for it; the rest at their defaults
  std::unique_ptr<capture::VirtualCamera> camera;
};

Result<BenchCamera> benchCamera(int w, int h, double fps, int loop_frames, uint64_t frame_limit) {
  BenchCamera b;
  b.rig = decode::defaultVirtualRig(w, h);
  auto scene = capture::parseSceneSpec("head at=0,0,800 sway=4,12,0 period=30");
  if (!scene) return scene.status();
  capture::PhotometricOptions photometric;
  photometric.exposure = 0.6;
  decode::PatternSetSpec spec;
  spec.method = decode::AbsoluteMethod::kGeometric;
  spec.projector_width = b.rig.projector.width;
  spec.projector_height = b.rig.projector.height;
  const double z_min = 680.0, z_max = 920.0;
  spec.period = std::ceil(1.05 * decode::geometricPeriodFor(b.rig, spec.orientation, z_min, z_max));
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

namespace {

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

}  // namespace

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
  p.option("sizes", "LIST", "comma-separated WxH sizes", "640x480,1280x1024,1920x1080");
  p.option("frames", "N", "preview frames timed per size", "120");
  p.option("pipeline-frames", "N", "camera frames per pipeline run", "300");
  if (const auto code = parseCommandLine(p, "bench preview", argc, argv, false)) return *code;
  auto frames = p.getInt("frames", 120, 10, 100000);
  auto pipeline_frames = p.getInt("pipeline-frames", 300, 30, 100000);
  for (const Status* s : {&frames.status(), &pipeline_frames.status()}) {
    if (!s->isOk()) return reportFailure("bench", *s);
  }
  if (!render::displayAvailable())
    return reportFailure("bench", ioError("no display: run it under xvfb-run or on a desktop"));
  auto parsed_sizes = parseSizes(p.get("sizes").value_or("640x480,1280x1024,1920x1080"));
  if (!parsed_sizes) return reportFailure("bench", parsed_sizes.status());
  const std::vector<std::pair<int, int>> sizes = *parsed_sizes;
  std::printf("fringe bench preview: %d preview frames per size, default decimation, %u cores\n",
              *frames, std::thread::hardware_concurrency());
  for (const auto& [w, h] : sizes) {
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
    for (int i = 0; i < *frames; ++i) {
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
      auto bench = benchCamera(w, h, 60.0, 30, uint64_t(*pipeline_frames));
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
  p.option("sizes", "LIST", "comma-separated WxH sizes", "640x480,1280x1024,1920x1080");
  p.option("repeat", "N", "timed runs per measurement", "101");
  if (const auto code = parseCommandLine(p, "bench capture", argc, argv, false)) return *code;
  auto repeat = p.getInt("repeat", 101, 3, 100000);
  if (!repeat) return reportFailure("bench", repeat.status());
  auto parsed_sizes = parseSizes(p.get("sizes").value_or("640x480,1280x1024,1920x1080"));
  if (!parsed_sizes) return reportFailure("bench", parsed_sizes.status());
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
    for (int i = 0; i < *repeat; ++i) {
      const auto start = std::chrono::steady_clock::now();
      fn();
      t.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
              .count());
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
  };
  for (const auto& [w, h] : *parsed_sizes) {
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

int runBench(int argc, char** argv) {
  if (argc >= 1 && std::string(argv[0]) == "preview") return benchPreview(argc - 1, argv + 1);
  if (argc >= 1 && std::string(argv[0]) == "pipeline") return benchPipeline(argc - 1, argv + 1);
  if (argc >= 1 && std::string(argv[0]) == "record") return benchRecord(argc - 1, argv + 1);
  if (argc >= 1 && std::string(argv[0]) == "capture") return benchCapture(argc - 1, argv + 1);
  if (argc >= 1 && std::string(argv[0]) == "sync") return benchSync(argc - 1, argv + 1);
  if (argc >= 1 && std::string(argv[0]) == "calibrate") return benchCalibration(argc - 1, argv + 1);
  if (argc >= 1 && std::string(argv[0]) == "startup") return benchStartup(argc - 1, argv + 1);
  if (argc < 1 || std::string(argv[0]) != "decode") {
    if (argc >= 1 && (std::string(argv[0]) == "--help" || std::string(argv[0]) == "-h")) {
      std::puts(
          "Usage: fringe bench decode|pipeline|record|preview|capture|sync|calibrate|startup "
          "[options]   "
          "(fringe bench "
          "decode --help)");
      return 0;
    }
    return reportFailure("bench",
                         invalidArgument("expected a benchmark name: decode, pipeline, record, "
                                         "preview, capture, sync, calibrate or startup"));
  }
  ArgParser p(
      "bench decode", "[options]",
      "Times the full decode (wrapped phase, quality ranking, unwrapping, depth and point\n"
      "cloud) on synthetic fringe captures (a sphere on a plane, period 24 px, 1 grey level\n"
      "of noise), one thread pinned to one core, next to the seed's algorithm and OpenCV\n"
      "contrib's structured_light in the same run. Medians of --repeat runs. Also times the\n"
      "wrapped-phase kernel on every SIMD target against the double-precision reference.\n"
      "Benchmarks print figures; the tests check correctness.");
  p.option("sizes", "LIST", "comma-separated WxH sizes", "640x480,1280x1024,1920x1080");
  p.option("repeat", "N", "timed runs per Fringe measurement (baselines run fewer)", "21");
  p.flag("json", "one JSON object per line instead of the table");
  p.flag("no-opencv", "skip the OpenCV contrib baseline");
  p.flag("no-seed", "skip the seed-algorithm baseline");
  p.flag("no-pin", "do not pin the process to one CPU core");
  p.flag("calib",
         "also time calibrated (metric) decoding of each absolute method on the virtual rig");
  p.flag("calib-only", "time only the calibrated decoding (implies --calib)");
  if (const auto code = parseCommandLine(p, "bench decode", argc - 1, argv + 1, false))
    return *code;
  auto repeat = p.getInt("repeat", 21, 1, 10000);
  if (!repeat) return reportFailure("bench", repeat.status());
  auto parsed_sizes = parseSizes(p.get("sizes").value_or("640x480,1280x1024,1920x1080"));
  if (!parsed_sizes) return reportFailure("bench", parsed_sizes.status());
  const std::vector<std::pair<int, int>> sizes = *parsed_sizes;
  const bool json = p.has("json");
  if (!p.has("no-pin")) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(sched_getcpu() >= 0 ? sched_getcpu() : 0, &set);
    sched_setaffinity(0, sizeof(set), &set);
  }
  cv::setNumThreads(1);
  const std::string best_target = decode::activeSimdTarget();
  if (!json) {
    std::printf(
        "fringe bench decode: one thread%s, SIMD target %s, synthetic sphere, period 24 px, "
        "noise 1 DN, medians of %d\n",
        p.has("no-pin") ? "" : " pinned to one core", best_target.c_str(), *repeat);
  }

  for (const auto& [w, h] : sizes) {
    const std::string size = std::to_string(w) + "x" + std::to_string(h);
    capture::SyntheticOptions scene;
    scene.width = w;
    scene.height = h;
    scene.period_pixels = 24.0;
    scene.shape = capture::SyntheticShape::kSphere;
    if (p.has("calib") || p.has("calib-only")) {
      const Status status = benchMetric(size, w, h, *repeat, json);
      if (!status.isOk()) return reportFailure("bench", status);
      if (p.has("calib-only")) continue;
    }
    auto cap = capture::renderSyntheticFringes(scene);
    if (!cap) return reportFailure("bench", cap.status());

    const Row quality =
        timeFringe(size, "fringe-quality", *cap, decode::UnwrapMode::kQuality, *repeat);
    printRow(quality, json);
    const Row fast = timeFringe(size, "fringe-fast", *cap, decode::UnwrapMode::kFast, *repeat);
    printRow(fast, json);

    const int baseline_repeats = std::max(1, std::min(*repeat, w * h > 1000000 ? 3 : 5));
    Row seed{size, "seed-baseline", {}, 0.0, ""};
    if (!p.has("no-seed")) {
      std::vector<double> wrap, unwrap, depth, total;
      std::size_t points = 0;
      for (int i = 0; i < baseline_repeats; ++i) {
        const auto t = bench::runSeedBaseline(cap->frames8[0].data(), cap->frames8[1].data(),
                                              cap->frames8[2].data(), w, h, 0.1f, 130.0f, 24.0f);
        wrap.push_back(t.wrap_ms);
        unwrap.push_back(t.unwrap_ms);
        depth.push_back(t.depth_ms);
        total.push_back(t.total_ms);
        points = t.points;
      }
      seed.stages = {
          {"wrap", median(wrap)}, {"unwrap", median(unwrap)}, {"depth+cloud", median(depth)}};
      seed.total_ms = median(total);
      seed.note = "points " + std::to_string(points);
      printRow(seed, json);
    }
    Row opencv{size, "opencv-contrib", {}, 0.0, ""};
    if (!p.has("no-opencv")) {
      std::vector<double> phase, unwrap, total;
      for (int i = 0; i < std::min(baseline_repeats, 3); ++i) {
        const auto t = bench::runOpenCvBaseline(cap->frames8[0].data(), cap->frames8[1].data(),
                                                cap->frames8[2].data(), w, h, int(w / 24), false);
        if (!t.ok) {
          opencv.note = "failed: " + t.error.substr(0, 200);
          break;
        }
        phase.push_back(t.phase_ms);
        unwrap.push_back(t.unwrap_ms);
        total.push_back(t.total_ms);
      }
      if (!total.empty()) {
        opencv.stages = {{"phase", median(phase)}, {"unwrap", median(unwrap)}};
        opencv.total_ms = median(total);
        opencv.note = "(phase map + unwrap only: no depth or cloud)";
      }
      printRow(opencv, json);
    }

    auto ratio = [](const Row& a, const Row& b) {
      return a.total_ms > 0 && b.total_ms > 0 ? b.total_ms / a.total_ms : 0.0;
    };
    if (json) {
      nlohmann::json j = {{"bench", "decode"},
                          {"size", size},
                          {"ratios",
                           {{"quality_vs_opencv", ratio(quality, opencv)},
                            {"quality_vs_seed", ratio(quality, seed)},
                            {"fast_vs_opencv", ratio(fast, opencv)},
                            {"fast_vs_seed", ratio(fast, seed)}}}};
      std::printf("%s\n", j.dump().c_str());
    } else {
      std::printf(
          "%-10s speed-up         fringe-quality: %.1fx opencv-contrib, %.1fx seed;  "
          "fringe-fast: %.1fx opencv-contrib, %.1fx seed\n",
          size.c_str(), ratio(quality, opencv), ratio(quality, seed), ratio(fast, opencv),
          ratio(fast, seed));
    }

    // The wrapped-phase kernel alone on every SIMD target, and the double reference.
    Image<float> phase(w, h), modulation(w, h);
    Image<uint8_t> texture(w, h), state(w, h);
    const decode::WrapOutputs out{phase.view(), modulation.view(), texture.view(), state.view()};
    const decode::FrameTriplet<uint8_t> frames = {cap->frames8[0].cview(), cap->frames8[1].cview(),
                                                  cap->frames8[2].cview()};
    const decode::WrapParams params;
    Row kernel{size, "wrap-kernel", {}, 0.0, ""};
    for (const std::string& target : decode::availableSimdTargets()) {
      if (!decode::selectSimdTarget(target).isOk()) continue;
      std::vector<double> t;
      for (int i = 0; i < *repeat; ++i) {
        Stopwatch sw;
        (void)decode::wrapPhase(frames, params, out);
        t.push_back(sw.elapsedMs());
      }
      kernel.stages[target] = median(t);
    }
    (void)decode::selectSimdTarget("auto");
    std::vector<double> t;
    for (int i = 0; i < 3; ++i) {
      Stopwatch sw;
      (void)decode::wrapPhaseReference(frames, params, out);
      t.push_back(sw.elapsedMs());
    }
    kernel.stages["reference-double"] = median(t);
    kernel.note = "(ms per frame for each SIMD target)";
    printRow(kernel, json);
  }
  return 0;
}

}  // namespace fringe::tools
