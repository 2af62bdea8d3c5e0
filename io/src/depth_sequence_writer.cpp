// The per-frame export sequence; see depth_sequence_writer.h.
#include "fringe/io/depth_sequence_writer.h"

#include <cstdio>
#include <filesystem>

#include "fringe/io/atomic_file.h"
#include "fringe/io/writers.h"

namespace fringe::io {

DepthSequenceWriter::DepthSequenceWriter(const DepthSequenceOptions& options)
    : options_(options), queue_(options.queue_frames, options.policy) {}

DepthSequenceWriter::~DepthSequenceWriter() {
  finish();
}

Result<std::unique_ptr<DepthSequenceWriter>> DepthSequenceWriter::start(
    const DepthSequenceOptions& options) {
  if (options.directory.empty()) return invalidArgument("the depth writer needs an output folder");
  FRINGE_RETURN_IF_ERROR(prepareOutputDirectory(options.directory));
  std::unique_ptr<DepthSequenceWriter> writer(new DepthSequenceWriter(options));
  writer->thread_ = std::thread([w = writer.get()] { w->run(); });
  return writer;
}

void DepthSequenceWriter::submit(decode::SharedDepthFrame frame) {
  submitted_.fetch_add(1, std::memory_order_relaxed);
  if (!queue_.push(std::move(frame))) not_written_.fetch_add(1, std::memory_order_relaxed);
}

void DepthSequenceWriter::run() {
  bool failed = false;
  while (auto frame = queue_.pop()) {
    if (failed) {
      not_written_.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    const Status s = write(**frame);
    if (!s.isOk()) {
      failed = true;
      not_written_.fetch_add(1, std::memory_order_relaxed);
      std::lock_guard<std::mutex> lock(error_mutex_);
      error_ = s.message();
      continue;
    }
    written_.fetch_add(1, std::memory_order_relaxed);
  }
}

Status DepthSequenceWriter::write(const decode::DepthFrame& frame) {
  char name[64];
  const std::filesystem::path dir(options_.directory);
  std::snprintf(name, sizeof(name), "depth-%08llu.exr",
                static_cast<unsigned long long>(frame.sequence));
  const auto ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(frame.captured.time_since_epoch())
          .count();
  ExrOptions exr;
  exr.fast_compression = true;
  exr.attributes = {{"fringe_sequence", std::to_string(frame.sequence)},
                    {"fringe_timestamp_ns", std::to_string(ns)},
                    {"fringe_depth_unit", "mm"}};
  const std::string depth_path = (dir / name).string();
  FRINGE_RETURN_IF_ERROR(writeExr(
      depth_path, {{"Z", frame.depth.cview()}, {"confidence", frame.confidence.cview()}}, exr));
  std::error_code ec;
  bytes_.fetch_add(uint64_t(std::filesystem::file_size(depth_path, ec)), std::memory_order_relaxed);
  if (options_.texture) {
    std::snprintf(name, sizeof(name), "texture-%08llu.png",
                  static_cast<unsigned long long>(frame.sequence));
    FRINGE_RETURN_IF_ERROR(
        writePng8((dir / name).string(), frame.texture.cview(), frame.texture.width(), 1));
  }
  if (options_.ply) {
    std::snprintf(name, sizeof(name), "cloud-%08llu.ply",
                  static_cast<unsigned long long>(frame.sequence));
    FRINGE_RETURN_IF_ERROR(
        writePly((dir / name).string(), frame.cloud.data(), frame.points, false));
  }
  return Status::ok();
}

DepthSequenceStats DepthSequenceWriter::finish() {
  if (!finished_) {
    finished_ = true;
    queue_.close();
    if (thread_.joinable()) thread_.join();
  }
  DepthSequenceStats s;
  s.submitted = submitted_.load();
  s.written = written_.load();
  s.dropped_queue_full = queue_.dropped();
  s.not_written_after_error = not_written_.load();
  s.bytes = bytes_.load();
  std::lock_guard<std::mutex> lock(error_mutex_);
  s.error = error_;
  return s;
}

}  // namespace fringe::io
