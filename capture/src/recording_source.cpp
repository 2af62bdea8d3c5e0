// See recording_source.h.
#include "fringe/capture/recording_source.h"

namespace fringe::capture {

Result<std::unique_ptr<RecordingSource>> RecordingSource::open(const std::string& path) {
  auto contents = io::mcap::read(path);
  if (!contents) return contents.status();
  auto raw = io::rawFrames(*contents);
  if (!raw) return badInput(path + ": " + raw.status().message());
  std::unique_ptr<RecordingSource> s(new RecordingSource());
  s->path_ = path;
  s->contents_ = std::move(contents.value());
  s->raw_ = std::move(raw.value());
  s->format_.width = s->raw_.width;
  s->format_.height = s->raw_.height;
  s->format_.bit_depth = s->raw_.bit_depth;
  return s;
}

Result<capture::ReadOutcome> RecordingSource::read(Frame& frame) {
  if (stopped_.load()) return capture::ReadOutcome::kStopped;
  if (next_ >= raw_.frames.size()) return capture::ReadOutcome::kEndOfStream;
  FRINGE_RETURN_IF_ERROR(io::copyRawFrame(contents_, raw_.frames[next_], frame));
  ++next_;
  return capture::ReadOutcome::kFrame;
}

Result<capture::ReadOutcome> RecordingSource::skip() {
  if (stopped_.load()) return capture::ReadOutcome::kStopped;
  if (next_ >= raw_.frames.size()) return capture::ReadOutcome::kEndOfStream;
  ++next_;
  return capture::ReadOutcome::kFrame;
}

std::string RecordingSource::describe() const {
  return "recording " + path_ + " (" + std::to_string(raw_.frames.size()) + " raw frames, " +
         std::to_string(raw_.width) + "x" + std::to_string(raw_.height) + ", " +
         std::to_string(raw_.bit_depth) + "-bit)";
}

}  // namespace fringe::capture
