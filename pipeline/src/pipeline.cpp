// The real-time pipeline; see pipeline.h.
#include "fringe/pipeline/pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>
#include <utility>

#include "order_chain.h"

namespace fringe::pipeline {
namespace {

bool threeFrame(decode::AbsoluteMethod m) {
  return m == decode::AbsoluteMethod::kGeometric || decode::hasMarker(m);
}

}  // namespace

decode::AbsoluteMethod defaultLiveMethod(const decode::RigCalibration& rig,
                                         decode::FringeOrientation orientation, double z_min,
                                         double z_max) {
  decode::Triangulator t;
  if (!t.prepare(rig, orientation).isOk()) return decode::AbsoluteMethod::kGeometric;
  const int x = rig.camera.width / 2, y = rig.camera.height / 2;
  const double z = 0.5 * (z_min + z_max);
  const bool vertical = orientation == decode::FringeOrientation::kVertical;
  // Projector pixels per camera pixel along the coded axis, over 8 camera pixels.
  const double step = std::fabs(t.coordinateAtDepth(vertical ? x + 4 : x, vertical ? y : y + 4, z) -
                                t.coordinateAtDepth(vertical ? x - 4 : x, vertical ? y : y - 4, z)) /
                      8.0;
  const bool resolved = std::isfinite(step) && step > 0 && kFineLivePeriod / step >= kMinCameraPixelsPerFringe;
  return resolved ? kDefaultLiveMethod : decode::AbsoluteMethod::kGeometric;
}

decode::ResponseModel livePrecompensation(const decode::RigCalibration& rig) {
  return rig.response.isLinear() ? decode::ResponseModel{} : rig.response;
}

double livePeriod(const decode::RigCalibration& rig, decode::AbsoluteMethod method,
                  decode::FringeOrientation orientation, double z_min, double z_max) {
  if (method != decode::AbsoluteMethod::kGeometric) return kFineLivePeriod;
  return std::ceil(1.05 * decode::geometricPeriodFor(rig, orientation, z_min, z_max));
}

int liveMarkerSpacing(const decode::RigCalibration& rig, const decode::PatternSetSpec& spec, double z_min,
                      double z_max) {
  if (!decode::hasMarker(spec.method)) return 0;
  const int extent =
      spec.orientation == decode::FringeOrientation::kVertical ? rig.projector.width : rig.projector.height;
  return decode::markerSpacingFor(rig, spec.orientation, z_min, z_max, spec.period, extent);
}

int liveMarkerFamilies(const decode::PatternSetSpec& spec) {
  return decode::hasMarker(spec.method) ? decode::markerFamiliesFor(spec.marker_spacing) : 1;
}

std::vector<std::string> PipelineOptions::check() const {
  std::vector<std::string> problems = decode.check();
  if (!threeFrame(decode.patterns.method)) {
    problems.push_back("the live pipeline decodes three-frame sets: method tracked, geometric or marker");
  }
  for (auto& p : checkStages()) problems.push_back(std::move(p));
  return problems;
}

std::vector<std::string> PipelineOptions::checkStages() const {
  std::vector<std::string> problems;
  if (workers < 1 || workers > 16) problems.push_back("decode workers must be 1..16");
  if (ring_frames < 2 || ring_frames > 1024)
    problems.push_back("the camera ring needs 2..1024 frames");
  if (writer_queue_frames < 1 || writer_queue_frames > 1024)
    problems.push_back("the writer queue needs 1..1024 frames");
  if (!(temporal_alpha >= 0.0 && temporal_alpha <= 1.0))
    problems.push_back("the temporal filter's alpha must be 0..1");
  if (!(temporal_gate_mm > 0.0))
    problems.push_back("the temporal filter's gate must be positive (mm)");
  return problems;
}

void LatencyHistogram::record(double ms) {
  const int bucket = std::clamp(int(ms / kBucketMs), 0, kBuckets - 1);
  buckets_[std::size_t(bucket)].fetch_add(1, std::memory_order_relaxed);
  count_.fetch_add(1, std::memory_order_relaxed);
}

double LatencyHistogram::percentile(double p) const {
  const uint64_t n = count();
  if (n == 0) return 0.0;
  const uint64_t rank = uint64_t(std::ceil(p / 100.0 * double(n)));
  uint64_t seen = 0;
  for (int b = 0; b < kBuckets; ++b) {
    seen += buckets_[std::size_t(b)].load(std::memory_order_relaxed);
    if (seen >= std::max<uint64_t>(rank, 1)) return (b + 1) * kBucketMs;  // the bucket's upper edge
  }
  return kBuckets * kBucketMs;
}

std::vector<PipelineTotals::Edge> PipelineTotals::edges() const {
  std::vector<Edge> e;
  e.push_back({"camera -> ring",
               source_frames,
               window.frames,
               {{"ring_full", ring_full}, {"pool_exhausted", pool_exhausted}}});
  e.push_back({"ring -> sliding window",
               window.frames,
               window.windows,
               {{"unknown_pattern", window.unknown_pattern},
                {"filling_after_start", window.filling_after_start},
                {"filling_after_sequence_gap", window.filling_after_gap},
                {"filling_after_pattern_mismatch", window.filling_after_pattern}}});
  e.push_back({"window -> decode",
               window.windows,
               depth_frames,
               {{"decode_failed", decode_failed}, {"depth_pool_exhausted", depth_pool_exhausted}}});
  if (has_writer) {
    e.push_back({"decode -> writer",
                 depth_frames,
                 writer.written,
                 {{"queue_full", writer.dropped_queue_full},
                  {"not_written_after_error", writer.not_written_after_error}}});
  }
  if (has_recorder) {
    e.push_back({"decode -> recorder",
                 depth_frames,
                 recorder.recorded,
                 {{"queue_full", recorder.dropped_queue_full},
                  {"not_recorded_after_error", recorder.not_recorded_after_error}}});
  }
  return e;
}

bool PipelineTotals::accountsForEveryFrame() const {
  const uint64_t framed = window.windows + window.fillingTotal() + window.unknown_pattern;
  const uint64_t window_outcomes = depth_frames + decode_failed + depth_pool_exhausted;
  return source_frames == ring_full + pool_exhausted + window.frames && window.frames == framed &&
         window.windows == window_outcomes;
}

Pipeline::Pipeline(std::unique_ptr<capture::FrameSource> source, const PipelineOptions& options,
                   int width, int height, int bit_depth)
    : source_(std::move(source)),
      options_(options),
      frames_(options.ring_frames + std::size_t(options.workers) * 3 + 12 + source_->buffersHeld(),
              [&](std::size_t) { return makeFrame(width, height, bit_depth); }),
      depth_frames_(std::size_t(options.workers) * 3 + 2 * options.writer_queue_frames + 8,
                    [&](std::size_t) { return decode::makeDepthFrame(width, height); }),
      ring_(options.ring_frames),
      work_(std::size_t(options.workers) * 2, QueuePolicy::kBlock),
      done_(std::size_t(options.workers) * 2 + 2, QueuePolicy::kBlock),
      preview_() {}

Pipeline::~Pipeline() {
  stop();
}

Result<std::unique_ptr<Pipeline>> Pipeline::create(std::unique_ptr<capture::FrameSource> source,
                                                   const decode::RigCalibration& rig,
                                                   const PipelineOptions& options) {
  if (const auto problems = options.check(); !problems.empty())
    return invalidArgument(joinProblems(problems));
  if (!source) return invalidArgument("the pipeline needs a frame source");
  const capture::SourceFormat format = source->format();
  if (const auto problems = rig.checkImageSize(format.width, format.height); !problems.empty()) {
    return badInput(problems.back());
  }
  std::unique_ptr<Pipeline> p(
      new Pipeline(std::move(source), options, format.width, format.height, format.bit_depth));
  // A pipeline that fails to build is never started: its destructor's stop() must not start the
  // stages only to stop them (without its decoders the fan-out would wait for ever).
  auto fail = [&p](Status status) {
    p->stopped_.store(true);
    return status;
  };
  if (options.decode.patterns.method == decode::AbsoluteMethod::kTracked)
    p->order_chain_ = std::make_unique<OrderChain>(format.width, format.height);
  const bool split = options.splitsWindows(format.width, format.height);
  if (split && options.workers > 1) p->bands_ = std::make_unique<RowBands>(options.workers);
  for (int i = 0; i < (split ? 1 : options.workers); ++i) {
    auto decoder = std::make_unique<decode::MetricDecoder>();
    if (Status prepared = decoder->prepare(rig, options.decode); !prepared.isOk()) return fail(prepared);
    decoder->setRowBands(p->bands_.get());
    if (p->order_chain_) {
      p->order_links_.push_back(std::make_unique<OrderChainLink>(*p->order_chain_));
      decoder->setOrderTrack(p->order_links_.back().get());
    }
    p->decoders_.push_back(std::move(decoder));
  }
  if (options.self_check) {
    auto check = decode::PatternSelfCheck::create(format.width, format.height,
                                                  options.self_check_options);
    if (!check) return fail(check.status());
    p->self_check_.emplace(std::move(check.value()));
  }
  if (!options.output_dir.empty()) {
    io::DepthSequenceOptions w;
    w.directory = options.output_dir;
    w.texture = options.write_texture;
    w.ply = options.write_ply;
    w.queue_frames = options.writer_queue_frames;
    w.policy = p->source_->live() ? QueuePolicy::kDropOldest : QueuePolicy::kBlock;
    auto writer = io::DepthSequenceWriter::start(w);
    if (!writer) return fail(writer.status());
    p->writer_ = std::move(writer.value());
  }
  if (!options.recording.path.empty()) {
    io::RecorderOptions r = options.recording;
    r.width = format.width;
    r.height = format.height;
    r.raw_bit_depth = format.bit_depth;
    r.policy = p->source_->live() ? QueuePolicy::kDropOldest : QueuePolicy::kBlock;
    r.has_camera = true;
    r.camera = rig.camera;
    r.queue_frames = options.writer_queue_frames;  // the depth-frame pool has room for it
    r.metadata["camera_width"] = std::to_string(format.width);
    r.metadata["camera_height"] = std::to_string(format.height);
    r.metadata["depth_unit"] = r.depth_encoding == io::DepthEncoding::kFloatMetres
                                   ? "m (REP 118) on /fringe/depth"
                                   : "16UC1 counts of scale_mm (channel metadata) on /fringe/depth";
    r.metadata["source"] = p->source_->describe();
    auto recorder = io::DepthRecorder::start(r);
    if (!recorder) return fail(recorder.status());
    p->recorder_ = std::move(recorder.value());
  }
  return p;
}

void Pipeline::start() {
  if (started_.exchange(true)) return;
  start_time_ = monotonicNow();
  fanout_thread_ = std::thread([this] { fanoutLoop(); });
  const int decoders = int(decoders_.size());
  workers_running_.store(decoders);
  for (int i = 0; i < decoders; ++i)
    worker_threads_.emplace_back([this, i] { workerLoop(i); });
  framer_thread_ = std::thread([this] { framerLoop(); });
  capture_thread_ = std::thread([this] { captureLoop(); });
}

void Pipeline::requestStop(const std::string& reason) {
  {
    std::lock_guard<std::mutex> lock(totals_mutex_);
    if (stop_reason_.empty()) stop_reason_ = reason;
  }
  source_->stop();
}

void Pipeline::captureLoop() {
  const bool live = source_->live();
  // A zero-copy camera takes its device's buffers from the pool now.
  if (Status primed = source_->prime(frames_); !primed.isOk()) {
    std::lock_guard<std::mutex> lock(totals_mutex_);
    source_error_ = primed.message();
    if (stop_reason_.empty()) stop_reason_ = "source error";
    ring_.close();
    return;
  }
  for (;;) {
    auto handle = frames_.acquire();
    if (!handle) {
      if (!live) {  // offline: wait for a buffer, lose nothing
        std::this_thread::sleep_for(std::chrono::microseconds(200));
        continue;
      }
      auto skipped = source_->skip();
      if (!skipped || *skipped != capture::ReadOutcome::kFrame) break;
      source_frames_.fetch_add(1, std::memory_order_relaxed);
      pool_exhausted_.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    auto got = source_->exchange(*handle);
    if (!got) {
      std::lock_guard<std::mutex> lock(totals_mutex_);
      source_error_ = got.status().message();
      if (stop_reason_.empty()) stop_reason_ = "source error";
      break;
    }
    if (*got != capture::ReadOutcome::kFrame) {
      std::lock_guard<std::mutex> lock(totals_mutex_);
      if (stop_reason_.empty())
        stop_reason_ = *got == capture::ReadOutcome::kEndOfStream ? "end of stream" : "stopped";
      break;
    }
    source_frames_.fetch_add(1, std::memory_order_relaxed);
    if (ring_.tryPush(*handle)) continue;
    if (live) {
      ring_full_.fetch_add(1, std::memory_order_relaxed);
      continue;  // the handle drops here: its buffer goes back to the pool
    }
    while (!ring_.tryPush(*handle)) std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  source_->release();  // a zero-copy camera stops and gives its held frames back
  ring_.close();
}

void Pipeline::framerLoop() {
  uint64_t index = 0;
  while (auto frame = ring_.pop()) {
    // The timeline's assignment is recorded with the raw frame (a replay has no timeline);
    // the self-check, which needs only the frames, runs again on a replay.
    if (options_.assign_patterns) options_.assign_patterns(**frame);
    if (recorder_) recorder_->submitRaw(**frame);  // every camera frame, before any decoding
    if (self_check_) self_check_->check(**frame);
    auto window = window_.push(std::move(*frame).share());
    const decode::SlidingWindowStats& s = window_.stats();
    windows_.store(s.windows, std::memory_order_relaxed);
    filling_.store(s.fillingTotal(), std::memory_order_relaxed);
    unknown_.store(s.unknown_pattern, std::memory_order_relaxed);
    restarts_gap_.store(s.restarts_gap, std::memory_order_relaxed);
    restarts_pattern_.store(s.restarts_pattern, std::memory_order_relaxed);
    if (!window) continue;
    Work work;
    work.index = index++;
    work.window = std::move(*window);
    work_.push(std::move(work));
  }
  {
    std::lock_guard<std::mutex> lock(totals_mutex_);
    window_stats_ = window_.stats();
    if (self_check_) self_check_stats_ = self_check_->stats();
  }
  window_.reset();
  work_.close();
}

void Pipeline::workerLoop(int worker) {
  decode::MetricDecoder& decoder = *decoders_[std::size_t(worker)];
  OrderChainLink* link = order_chain_ ? order_links_[std::size_t(worker)].get() : nullptr;
  std::vector<ImageView<const uint8_t>> views8(3);
  std::vector<ImageView<const uint16_t>> views16(3);
  while (auto work = work_.pop()) {
    Done done;
    done.index = work->index;
    const decode::DecodeWindow& w = work->window;
    if (link) link->begin(work->index, w.sequence);
    auto slot = depth_frames_.acquire();
    if (!slot) {
      if (link) link->publish({});  // the decoder never sees this window
      done.pool_exhausted = true;
      depth_pool_exhausted_.fetch_add(1, std::memory_order_relaxed);
      done_.push(std::move(done));
      continue;
    }
    Stopwatch timer;
    Status status;
    const bool motion = options_.motion_rule && bool(w.cycle_before);
    if (w.newest->info.bit_depth == 8) {
      for (int k = 0; k < 3; ++k)
        views8[std::size_t(k)] = w.by_pattern[std::size_t(k)]->pixels8.cview();
      status = motion ? decoder.decode(views8, w.newest->pixels8.cview(),
                                       w.cycle_before->pixels8.cview(), w.sequence)
                      : decoder.decode(views8);
    } else {
      for (int k = 0; k < 3; ++k)
        views16[std::size_t(k)] = w.by_pattern[std::size_t(k)]->pixels16.cview();
      const int bits = w.newest->info.bit_depth;
      status = motion ? decoder.decode(views16, bits, w.newest->pixels16.cview(),
                                       w.cycle_before->pixels16.cview(), w.sequence)
                      : decoder.decode(views16, bits);
    }
    if (!status.isOk()) {
      decode_failed_.fetch_add(1, std::memory_order_relaxed);
      done_.push(std::move(done));
      continue;
    }
    decode::DepthFrame& out = **slot;  // this worker's until pushed below
    decoder.swapOutputs(out.depth, out.confidence, out.texture, out.cloud);
    out.points = decoder.result().cloud_size;
    out.rejected_motion = decoder.result().rejected_motion;
    out.tracked_regions = decoder.result().tracked_regions;
    out.sequence = w.sequence;
    out.captured = w.timestamp;
    out.decode_ms = timer.elapsedMs();
    out.decoded = monotonicNow();
    motion_rejected_.fetch_add(out.rejected_motion, std::memory_order_relaxed);
    decode_time_.record(out.decode_ms);
    done.frame = std::move(*slot);
    done_.push(std::move(done));
  }
  if (workers_running_.fetch_sub(1) == 1) done_.close();
}

void Pipeline::fanoutLoop() {
  // Results arrive in any order from several workers; window numbers are dense, so a small
  // ring of pending results indexed by number restores the order without allocating.
  constexpr std::size_t kPending = 256;
  std::array<std::optional<Done>, kPending> pending{};
  uint64_t next = 0;
  auto release = [&](Done& d) {
    if (!d.frame) return;
    if (options_.temporal_alpha > 0.0) temporalFilter(*d.frame);
    decode::SharedDepthFrame frame = std::move(d.frame).share();  // read-only from here on
    depth_out_.fetch_add(1, std::memory_order_relaxed);
    latency_.record(toMs(frame->decoded - frame->captured));
    if (options_.on_depth) options_.on_depth(frame);
    if (writer_) writer_->submit(frame);
    if (recorder_) recorder_->submit(frame);
    decode::SharedDepthFrame replaced;
    {
      std::lock_guard<std::mutex> lock(preview_mutex_);
      replaced = std::exchange(preview_, std::move(frame));
    }  // the frame it replaced returns to its pool here, outside the lock
  };
  while (auto done = done_.pop()) {
    pending[done->index % kPending] = std::move(*done);
    while (pending[next % kPending] && pending[next % kPending]->index == next) {
      Done d = std::move(*pending[next % kPending]);
      pending[next % kPending].reset();
      release(d);
      ++next;
    }
  }
  fanout_done_.store(true);
}

void Pipeline::temporalFilter(decode::DepthFrame& frame) {
  const int w = frame.depth.width(), h = frame.depth.height();
  // A new run of windows (after a restart or the first frame) starts the filter afresh.
  const bool continues = filtered_valid_ && frame.sequence == filtered_sequence_ + 1;
  filtered_.reset(w, h);
  filtered_sequence_ = frame.sequence;
  filtered_valid_ = true;
  const float alpha = float(options_.temporal_alpha);
  const float gate = float(options_.temporal_gate_mm);
  std::size_t point = 0;
  for (std::size_t i = 0; i < frame.depth.pixelCount(); ++i) {
    const float z = frame.depth.data()[i];
    float& f = filtered_.data()[i];
    if (!std::isfinite(z)) {
      f = z;
      continue;
    }
    const float out =
        continues && std::isfinite(f) && std::fabs(z - f) < gate ? f + alpha * (z - f) : z;
    f = out;
    frame.depth.data()[i] = out;
    // The cloud holds the valid pixels in row order: scale the point along its ray.
    decode::CloudPoint& p = frame.cloud[point++];
    const float scale = out / p.z;
    p.x *= scale;
    p.y *= scale;
    p.z = out;
  }
}

decode::SharedDepthFrame Pipeline::latest() {
  std::lock_guard<std::mutex> lock(preview_mutex_);
  return preview_;
}

PipelineTotals Pipeline::snapshot() const {
  PipelineTotals t;
  t.source_frames = source_frames_.load();
  t.ring_full = ring_full_.load();
  t.pool_exhausted = pool_exhausted_.load();
  t.window.windows = windows_.load();
  t.window.unknown_pattern = unknown_.load();
  t.window.restarts_gap = restarts_gap_.load();
  t.window.restarts_pattern = restarts_pattern_.load();
  t.window.filling_after_start = filling_.load();  // the split by reason is in stop()'s totals
  t.window.frames = t.window.windows + t.window.filling_after_start + t.window.unknown_pattern;
  t.depth_frames = depth_out_.load();
  t.decode_failed = decode_failed_.load();
  t.depth_pool_exhausted = depth_pool_exhausted_.load();
  t.motion_rejected_pixels = motion_rejected_.load();
  t.latency_p50_ms = latency_.percentile(50);
  t.latency_p99_ms = latency_.percentile(99);
  t.decode_p50_ms = decode_time_.percentile(50);
  t.decode_p99_ms = decode_time_.percentile(99);
  t.seconds = started_.load() ? toMs(monotonicNow() - start_time_) / 1000.0 : 0.0;
  t.has_writer = bool(writer_);
  t.has_recorder = bool(recorder_);
  t.has_self_check = options_.self_check;
  if (recorder_) {
    t.recorder.recorded = recorder_->recorded();
    t.recorder.durable = recorder_->durableFrames();
    t.recorder.dropped_queue_full = recorder_->dropped();
  }
  if (writer_) {
    t.writer.written = writer_->written();
    t.writer.dropped_queue_full = writer_->dropped();
  }
  return t;
}

PipelineTotals Pipeline::stop() {
  if (stopped_.exchange(true)) {
    PipelineTotals t = snapshot();
    return t;
  }
  if (!started_.load()) start();
  if (!fanout_done_.load()) requestStop("stopped");
  // Front to back: each stage ends when the one before it has closed its queue.
  if (capture_thread_.joinable()) capture_thread_.join();
  if (framer_thread_.joinable()) framer_thread_.join();
  for (auto& t : worker_threads_) {
    if (t.joinable()) t.join();
  }
  if (fanout_thread_.joinable()) fanout_thread_.join();
  PipelineTotals t = snapshot();
  {
    std::lock_guard<std::mutex> lock(totals_mutex_);
    t.window = window_stats_;
    t.self_check = self_check_stats_;
    t.stop_reason = stop_reason_;
    t.source_error = source_error_;
  }
  {
    std::lock_guard<std::mutex> lock(preview_mutex_);
    preview_.reset();
  }
  if (writer_) t.writer = writer_->finish();
  if (recorder_) {
    char totals[512];
    std::snprintf(
        totals, sizeof(totals),
        "{\"frames_in\":%llu,\"depth_frames\":%llu,\"ring_full\":%llu,\"pool_exhausted\":%llu,"
        "\"unknown_pattern\":%llu,\"decode_failed\":%llu,\"restarts_sequence_gap\":%llu,"
        "\"restarts_pattern_mismatch\":%llu}",
        static_cast<unsigned long long>(t.source_frames),
        static_cast<unsigned long long>(t.depth_frames),
        static_cast<unsigned long long>(t.ring_full),
        static_cast<unsigned long long>(t.pool_exhausted),
        static_cast<unsigned long long>(t.window.unknown_pattern),
        static_cast<unsigned long long>(t.decode_failed),
        static_cast<unsigned long long>(t.window.restarts_gap),
        static_cast<unsigned long long>(t.window.restarts_pattern));
    t.recorder = recorder_->finish(t.stop_reason, totals);
    t.has_recorder = true;
  }
  return t;
}

}  // namespace fringe::pipeline
