// The real-time pipeline: camera source -> ring -> sliding window -> decode workers ->
// in-order fan-out to the sinks (disk writer, live preview slot, statistics).
//
//   capture thread   FrameSource::exchange: a pooled frame filled by copy, or — a zero-copy
//                    camera — swapped for one its driver filled in place (the camera holds
//                    buffersHeld() pooled frames queued in the device, primed at the start and
//                    released at the end); SpscRing (reject when full: counted ring_full; pool
//                    empty: the frame time is skipped, counted pool_exhausted). Offline sources
//                    wait for room instead: nothing is lost.
//   framer thread    SlidingWindow: each frame + the two before it -> one window (restarts
//                    counted); windows numbered densely; work queue (block: backpressure goes
//                    to the ring, where it is counted).
//   decode workers   one MetricDecoder each (three-frame method + motion rule), decoding
//                    into a pooled DepthFrame by buffer exchange; results queue (block). Split
//                    windows: one decoder whose passes run in row bands on `workers` threads.
//   fan-out thread   puts results back in window order, times them, and hands each depth
//                    frame to the writer (its own thread and drop-oldest queue) and the
//                    latest-only preview slot.
// Buffers: camera frames and depth frames are allocated once, in create(); each is owned by
// the stage holding its handle and returns to its pool when the last holder drops it (see
// docs/architecture.md). Stop: front to back — the source stops, every queue drains in
// order, the writer finishes its files; stop() returns within a few frame times.
#pragma once

#include <array>
#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "fringe/capture/frame_source.h"
#include "fringe/core/row_bands.h"
#include "fringe/core/bounded_queue.h"
#include "fringe/core/counters.h"
#include "fringe/core/frame.h"
#include "fringe/core/spsc_ring.h"
#include "fringe/decode/depth_frame.h"
#include "fringe/decode/metric_decoder.h"
#include "fringe/decode/pattern_check.h"
#include "fringe/decode/sliding_window.h"
#include "fringe/io/depth_recorder.h"
#include "fringe/io/depth_sequence_writer.h"

namespace fringe::pipeline {

class OrderChain;
class OrderChainLink;

// The method `fringe demo`, `run` and `record` use unless told, where the rig allows it
// (defaultLiveMethod): fine-period fringes (20 projector pixels) with fringe orders tracked
// from frame to frame (decode/order_track.h).
constexpr decode::AbsoluteMethod kDefaultLiveMethod = decode::AbsoluteMethod::kTracked;
// The tracked and marker methods' fringe period, projector pixels.
constexpr double kFineLivePeriod = 20.0;
// Camera pixels a fine fringe must span for the tracked method's spatial unwrapping and
// marker (fewer, and the geometric method is the default).
constexpr double kMinCameraPixelsPerFringe = 8.0;
// kDefaultLiveMethod where a fine fringe spans at least kMinCameraPixelsPerFringe camera
// pixels at the middle of the image and of [z_min, z_max]; else the geometric method.
decode::AbsoluteMethod defaultLiveMethod(const decode::RigCalibration& rig,
                                         decode::FringeOrientation orientation, double z_min,
                                         double z_max);
// The period a live method uses for the depth window [z_min, z_max]: the fine period for the
// tracked and marker methods; for the geometric method the finest that still resolves the
// whole window (geometricPeriodFor, 5 % to spare).
double livePeriod(const decode::RigCalibration& rig, decode::AbsoluteMethod method,
                  decode::FringeOrientation orientation, double z_min, double z_max);
// The marker stripes' spacing a live set of `spec`'s method and period has for the window
// [z_min, z_max] (decode::markerSpacingFor: a stripe every S fringes, told apart by the
// window); 0 (one stripe) for the geometric method or where the window is too wide for two.
int liveMarkerSpacing(const decode::RigCalibration& rig, const decode::PatternSetSpec& spec, double z_min,
                      double z_max);
// The response the live default's patterns are pre-compensated for: the calibration's measured
// projector response (fringe calibrate response), linear when it has none. `fringe patterns
// --live` writes them so and the live commands decode them so unless told otherwise.
decode::ResponseModel livePrecompensation(const decode::RigCalibration& rig);
// The stripe families a live set of `spec`'s method and spacing has (PatternSetSpec::
// marker_families, decode::markerFamiliesFor); 1 without the marker.
int liveMarkerFamilies(const decode::PatternSetSpec& spec);

struct PipelineOptions {
  // A three-frame method: tracked, geometric or marker. The tracked method's windows are
  // linked in order (each one's fringe orders from the one before).
  decode::MetricDecodeOptions decode;
  bool motion_rule = true;
  // Decode threads. With split_windows (the default for the tracked method: its windows wait
  // for each other anyway) one decoder takes the windows in turn and splits each one's
  // row-independent passes across the `workers` threads (core/row_bands.h), so a window's
  // depth comes sooner; otherwise each thread decodes whole windows side by side (more
  // throughput, each window as slow as one thread).
  int workers = 1;
  // kAuto: split for the tracked method up to 1280x1024 (measured with fringe bench pipeline
  // on two cores: 1280x1024 latency p50 19.8 -> 12.7 ms at the same 60 fps; at 1920x1080 a
  // window's sequential part dominates and whole windows side by side give more frames, 52
  // against 32 fps), whole windows otherwise.
  enum class WindowSplit { kAuto, kSplit, kWhole };
  WindowSplit split_windows = WindowSplit::kAuto;
  bool splitsWindows(int width, int height) const {
    if (split_windows != WindowSplit::kAuto) return split_windows == WindowSplit::kSplit;
    return decode.patterns.method == decode::AbsoluteMethod::kTracked &&
           int64_t(width) * int64_t(height) <= int64_t(1280) * 1024;
  }
  std::size_t ring_frames = 8;
  std::string output_dir;  // empty: no disk writer
  bool write_texture = true;
  bool write_ply = false;
  std::size_t writer_queue_frames = 8;
  // Temporal depth filter (off when 0): per pixel, depth <- depth_prev + alpha (depth -
  // depth_prev) while the change stays under temporal_gate_mm (noise); a larger change (motion,
  // an edge) or a window restart takes the new depth as is. Runs on the fan-out thread, in
  // frame order; the point cloud follows it.
  // MCAP recording (recording.path empty: none). The pipeline fills in the frame size, the
  // camera model, the queue policy (drop-oldest live, block offline) and the source metadata.
  io::RecorderOptions recording;
  double temporal_alpha = 0.0;
  double temporal_gate_mm = 4.0;
  // The image self-check (decode/pattern_check.h) on the framer thread, before the sliding
  // window: frames whose content contradicts their pattern are excluded (counted as unknown
  // pattern), and a slip in the sequence is realigned.
  bool self_check = false;
  // Called on the framer thread with every camera frame before the self-check and the window,
  // to set its pattern_index (software or hardware sync: TimelineAssigner). Empty: the
  // source's own labels stand.
  std::function<void(Frame&)> assign_patterns;
  decode::PatternCheckOptions self_check_options;
  // Called on the fan-out thread with every depth frame, in order (tests, tools). Must be
  // quick: the fan-out waits for it.
  std::function<void(const decode::SharedDepthFrame&)> on_depth;
  std::vector<std::string> check() const;
  // The part of check() about the pipeline's own stages (workers, ring, writer queue, temporal
  // filter), without the decode settings: what a command line can check before it renders.
  std::vector<std::string> checkStages() const;
};

// Fixed-bucket histogram of milliseconds (0.05 ms buckets to 1 s, then one overflow bucket):
// lock-free to record, no allocation.
class LatencyHistogram {
 public:
  void record(double ms);
  double percentile(double p) const;  // ms; 0 when empty
  uint64_t count() const { return count_.load(std::memory_order_relaxed); }

 private:
  static constexpr int kBuckets = 20001;
  static constexpr double kBucketMs = 0.05;
  std::array<std::atomic<uint32_t>, kBuckets> buckets_{};
  std::atomic<uint64_t> count_{0};
};

struct PipelineTotals {
  uint64_t source_frames = 0;  // frame times the source delivered (or that passed without a buffer)
  uint64_t ring_full = 0, pool_exhausted = 0;
  decode::SlidingWindowStats window;
  uint64_t depth_frames = 0;  // decoded and handed to the sinks, in order
  uint64_t decode_failed = 0, depth_pool_exhausted = 0;
  uint64_t motion_rejected_pixels = 0;
  // Per edge: what the stage before it produced, what the stage after it took, what was lost
  // on it and why (see DropReason).
  struct Edge {
    std::string name;
    uint64_t produced = 0, consumed = 0;
    std::vector<std::pair<std::string, uint64_t>> dropped;
  };
  std::vector<Edge> edges() const;
  io::DepthSequenceStats writer;
  bool has_writer = false;
  io::RecorderStats recorder;
  bool has_recorder = false;
  decode::SelfCheckStats self_check;
  bool has_self_check = false;
  double latency_p50_ms = 0, latency_p99_ms = 0, decode_p50_ms = 0, decode_p99_ms = 0;
  double seconds = 0;
  std::string stop_reason;
  std::string source_error;
  // frames in = depth out + dropped by reason + window restarts (frames that filled windows)
  bool accountsForEveryFrame() const;
};

class Pipeline {
 public:
  static Result<std::unique_ptr<Pipeline>> create(std::unique_ptr<capture::FrameSource> source,
                                                  const decode::RigCalibration& rig,
                                                  const PipelineOptions& options);
  ~Pipeline();

  void start();
  // Asks the source to stop; the stages drain behind it. Safe from any thread.
  void requestStop(const std::string& reason);
  // True once every stage has finished (source ended or stopped, queues drained).
  bool finished() const { return fanout_done_.load(); }
  // Stops (if not already), joins every thread front to back, finishes the writer.
  PipelineTotals stop();

  // Counters so far (cheap; for the once-a-second statistics line).
  PipelineTotals snapshot() const;
  std::size_t ringDepth() const { return ring_.size(); }
  std::size_t workDepth() const { return work_.size(); }
  std::size_t writerDepth() const { return writer_ ? writer_->queued() : 0; }
  std::size_t recorderDepth() const { return recorder_ ? recorder_->queued() : 0; }
  // The newest depth frame (latest-only slot), for a preview; empty until the first.
  decode::SharedDepthFrame latest();
  const capture::FrameSource& source() const { return *source_; }

 private:
  struct Work {
    uint64_t index = 0;  // dense window number, for reordering
    decode::DecodeWindow window;
  };
  struct Done {
    uint64_t index = 0;
    decode::DepthFrameHandle frame;  // empty: the window produced no depth frame
    bool pool_exhausted = false;
  };
  Pipeline(std::unique_ptr<capture::FrameSource> source, const PipelineOptions& options, int width,
           int height, int bit_depth);
  void captureLoop();
  void framerLoop();
  void workerLoop(int worker);
  void fanoutLoop();
  void temporalFilter(decode::DepthFrame& frame);

  std::unique_ptr<capture::FrameSource> source_;
  PipelineOptions options_;
  FramePool frames_;
  decode::DepthFramePool depth_frames_;
  SpscRing<FrameHandle> ring_;
  BoundedQueue<Work> work_;
  BoundedQueue<Done> done_;
  // The latest-only preview slot: the fan-out replaces it, readers copy it (a shared
  // reference: the frame stays valid while they hold it).
  std::mutex preview_mutex_;
  decode::SharedDepthFrame preview_;
  std::vector<std::unique_ptr<decode::MetricDecoder>> decoders_;
  std::unique_ptr<RowBands> bands_;  // split windows: the one decoder's band threads
  std::unique_ptr<OrderChain> order_chain_;                  // tracked method only
  std::vector<std::unique_ptr<OrderChainLink>> order_links_;  // one per worker
  std::unique_ptr<io::DepthSequenceWriter> writer_;
  std::unique_ptr<io::DepthRecorder> recorder_;
  decode::SlidingWindow window_;  // framer thread only
  std::optional<decode::PatternSelfCheck> self_check_;  // framer thread only
  Image<float> filtered_;         // fan-out thread only: the temporal filter's state
  uint64_t filtered_sequence_ = 0;
  bool filtered_valid_ = false;

  std::thread capture_thread_, framer_thread_, fanout_thread_;
  std::vector<std::thread> worker_threads_;
  std::atomic<int> workers_running_{0};
  std::atomic<bool> started_{false}, stopped_{false}, fanout_done_{false};
  MonotonicTime start_time_{};

  std::atomic<uint64_t> source_frames_{0}, ring_full_{0}, pool_exhausted_{0};
  std::atomic<uint64_t> windows_{0}, filling_{0}, unknown_{0}, restarts_gap_{0},
      restarts_pattern_{0};
  std::atomic<uint64_t> depth_out_{0}, decode_failed_{0}, depth_pool_exhausted_{0},
      motion_rejected_{0};
  LatencyHistogram latency_, decode_time_;
  mutable std::mutex totals_mutex_;
  decode::SlidingWindowStats window_stats_;  // copied by the framer at the end
  decode::SelfCheckStats self_check_stats_;  // likewise
  std::string stop_reason_, source_error_;
};

}  // namespace fringe::pipeline
