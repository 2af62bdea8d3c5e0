// `fringe play`: a recording's depth video through the sinks again, at its own pace.
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "args.h"
#include "commands.h"
#include "fringe/core/clock.h"
#include "fringe/core/stop_signal.h"
#include "fringe/decode/depth_frame.h"
#include "fringe/io/depth_recorder.h"
#include "fringe/io/depth_sequence_writer.h"
#include "fringe/io/mcap.h"
#include "fringe/io/model_file.h"
#include "fringe/io/recording.h"
#include "fringe/render/preview_window.h"
#include "fringe/render/view_math.h"
#include "live_options.h"
#include "option_checks.h"
#include "preview_options.h"

namespace fringe::tools {

namespace {

struct FrameMessages {
  const io::mcap::Message* depth = nullptr;
  const io::mcap::Message* confidence = nullptr;
  const io::mcap::Message* texture = nullptr;
};

// `fringe play`'s options. The new recording's are RecorderOptions' fields (its defaults, its
// check()); the frame size and what the played file carries are filled in later.
struct PlayOptions {
  double speed = 1.0;  // 1: as recorded
  bool fast = false;   // no pacing
  std::string output;  // also write the depth sequence here
  io::RecorderOptions recording;
  bool quiet = false;
  bool loop = false;
  PreviewChoice preview;
  std::vector<std::string> check() const {
    std::vector<std::string> problems;
    checkRange(problems, "speed", speed, 0.01, 1000.0);
    if (!recording.path.empty()) {
      io::RecorderOptions settings = recording;
      settings.width = settings.height = 1;  // the recording's, once it is read
      for (auto& problem : settings.check()) problems.push_back(std::move(problem));
    }
    return problems;
  }
};

}  // namespace

int runPlay(int argc, char** argv) {
  PlayOptions o;
  io::RecorderOptions& r = o.recording;
  r.policy = QueuePolicy::kBlock;  // offline: the recorder waits, nothing played is lost
  ArgParser p(
      "play", "FILE [--speed X | --fast] [-o DIR] [--record OUT] [--quiet]",
      "Plays a recording's depth video through the pipeline's sinks at its recorded pace:\n"
      "the statistics line (depth fps, gaps and drops as they were recorded), the depth\n"
      "sequence writer (-o DIR: EXR + texture PNG per frame) and the recorder (--record OUT:\n"
      "a new recording, e.g. with other compression or 16-bit depth). The live preview\n"
      "window joins these sinks with the OpenGL preview. Ctrl-C stops cleanly.");
  p.bind("speed", o.speed, "X", "playback speed, 1 = as recorded");
  p.bindFlag("fast", o.fast, "as fast as the sinks take the frames (no pacing)");
  p.bind("output", o.output, "DIR", "also write the depth sequence (EXR, texture PNG) here");
  p.alias('o', "output");
  p.bind("record", r.path, "OUT", "also record the played frames into a new MCAP file");
  addRecordingFormatOptions(p, r);
  p.bindFlag("quiet", o.quiet, "no statistics line each second");
  addPreviewOptions(p, o.preview);
  p.bindFlag("loop", o.loop,
             "play again from the start until stopped (or the preview window closes)");
  if (const auto code = parseCommandLine(p, "play", argc, argv, true)) return *code;
  if (p.positionals().size() != 1)
    return reportFailure("play", invalidArgument("give one recording file"));
  if (auto problems = o.check(); !problems.empty())
    return reportFailure("play", invalidArgument(joinProblems(problems)));
  const std::string path = p.positionals()[0];
  auto contents = io::mcap::read(path);
  if (!contents) return reportFailure("play", contents.status());
  const auto& c = *contents;

  // The frames in recorded order, with their confidence and texture.
  std::vector<uint64_t> order;
  std::map<uint64_t, FrameMessages> frames;
  std::map<std::string, uint64_t> events_by_kind;
  const io::mcap::ChannelRecord* depth_channel = nullptr;
  for (const auto& m : c.messages) {
    const std::string topic = io::topicOf(c, m.channel);
    if (topic == "/fringe/depth") {
      if (!frames.count(m.sequence)) order.push_back(m.sequence);
      frames[m.sequence].depth = &m;
      depth_channel = &c.channels.at(m.channel);
    } else if (topic == "/fringe/confidence") {
      frames[m.sequence].confidence = &m;
    } else if (topic == "/fringe/texture") {
      frames[m.sequence].texture = &m;
    } else if (topic == "/fringe/events") {
      const auto e = nlohmann::json::parse(m.data.begin(), m.data.end(), nullptr, false);
      if (e.is_object()) ++events_by_kind[e.value("kind", "unknown")];
    }
  }
  if (order.empty() || !depth_channel)
    return reportFailure("play", badInput(path + " has no depth frames"));
  io::ImageMessage first;
  if (!io::parseImage(frames[order.front()].depth->data, first))
    return reportFailure("play", badInput("the first depth message is not an Image"));
  const int width = int(first.width), height = int(first.height);
  if (width <= 0 || height <= 0 || width > 65536 || height > 65536)
    return reportFailure("play", badInput("depth frames of " + std::to_string(width) + "x" +
                                          std::to_string(height)));

  // The sinks, offline: they block rather than drop, so nothing played is lost.
  std::unique_ptr<io::DepthSequenceWriter> writer;
  if (!o.output.empty()) {
    io::DepthSequenceOptions w;
    w.directory = o.output;
    w.policy = QueuePolicy::kBlock;
    auto started = io::DepthSequenceWriter::start(w);
    if (!started) return reportFailure("play", started.status());
    writer = std::move(started.value());
  }
  std::unique_ptr<io::DepthRecorder> recorder;
  if (!r.path.empty()) {
    r.width = width;
    r.height = height;
    for (const auto& [name, data] : c.attachments) {
      if (name == "calibration.yml") r.calibration_yaml = data;
      if (name == "configuration.json") r.configuration_json = data;
    }
    if (auto rig = io::recordingCalibration(c);
        rig && rig->camera.width == width && rig->camera.height == height) {
      r.has_camera = true;
      r.camera = rig->camera;
    }
    r.metadata = {{"played_from", path}};
    auto started = io::DepthRecorder::start(r);
    if (!started) return reportFailure("play", started.status());
    recorder = std::move(started.value());
  }

  // The preview, through the recording's own camera model (or a plain pinhole of the frame's
  // size when it has none).
  std::unique_ptr<render::PreviewWindow> preview;
  {
    decode::LensModel lens;
    if (auto rig = io::recordingCalibration(c);
        rig && rig->camera.width == width && rig->camera.height == height) {
      lens = rig->camera;
    } else {
      lens.width = width;
      lens.height = height;
      lens.fx = lens.fy = width;
      lens.cx = 0.5 * (width - 1);
      lens.cy = 0.5 * (height - 1);
    }
    auto opened = openPreview(o.preview, lens, 0, 0, "Fringe preview: " + path);
    if (!opened) return reportFailure("play", opened.status());
    preview = std::move(opened.value());
  }
  decode::SharedDepthFrame newest;
  std::vector<std::string> hud;
  StopSignals signals;  // Ctrl-C ends the playback cleanly; so does closing the window
  auto refresh = [&] {
    if (!preview) return;
    preview->show(newest, hud);
    if (preview->closeRequested()) signals.requestStop();
  };
  decode::DepthFramePool pool(8,
                              [&](std::size_t) { return decode::makeDepthFrame(width, height); });
  const auto wall_start = std::chrono::steady_clock::now();
  const uint64_t t0 = frames[order.front()].depth->log_time;
  uint64_t played = 0, gaps = 0, gap_frames = 0, last_sequence = 0, second_played = 0;
  double last_print = 0;
  std::string stop = "end of recording";
  uint64_t pass_offset = 0;  // added to sequence numbers on each --loop pass (no false gaps)
  auto wall_pass = wall_start;
  for (std::size_t k = 0; k < order.size(); ++k) {
    if (signals.stopRequested()) {
      stop =
          signals.caught() == StopSignals::kOtherStop ? "preview window closed" : signals.reason();
      break;
    }
    const FrameMessages& fm = frames[order[k]];
    if (!fm.depth) continue;
    if (!o.fast) {
      const double due_s = double(fm.depth->log_time - t0) * 1e-9 / o.speed;
      const auto due = wall_pass + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                       std::chrono::duration<double>(due_s));
      while (std::chrono::steady_clock::now() < due && !signals.stopRequested()) {
        refresh();
        std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(
            due - std::chrono::steady_clock::now(), std::chrono::milliseconds(preview ? 8 : 20)));
      }
    }
    auto handle = pool.acquire();
    while (!handle) {  // every frame is still held by a sink: wait for one back
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      handle = pool.acquire();
    }
    decode::DepthFrame& f = **handle;
    io::ImageMessage image;
    if (!io::parseImage(fm.depth->data, image))
      return reportFailure(
          "play", badInput("depth of frame " + std::to_string(order[k]) + " is not an Image"));
    if (Status s = io::depthMillimetres(image, *depth_channel, f.depth); !s.isOk())
      return reportFailure("play",
                           badInput("frame " + std::to_string(order[k]) + ": " + s.message()));
    if (f.depth.width() != width || f.depth.height() != height)
      return reportFailure(
          "play", badInput("frame " + std::to_string(order[k]) + " changes the frame size"));
    f.confidence.reset(width, height);
    f.texture.reset(width, height);
    if (fm.confidence && io::parseImage(fm.confidence->data, image) &&
        image.size == f.confidence.pixelCount() * 4) {
      std::memcpy(f.confidence.data(), image.data, image.size);
    } else {
      std::fill(f.confidence.data(), f.confidence.data() + f.confidence.pixelCount(), 0.0f);
    }
    if (fm.texture && io::parseImage(fm.texture->data, image) &&
        image.size == f.texture.pixelCount()) {
      std::memcpy(f.texture.data(), image.data, image.size);
    } else {
      std::fill(f.texture.data(), f.texture.data() + f.texture.pixelCount(), uint8_t(0));
    }
    f.sequence = order[k] + pass_offset;
    f.captured = MonotonicTime(std::chrono::nanoseconds(fm.depth->log_time));
    f.decoded = f.captured;
    f.points = 0;
    if (played > 0 && f.sequence > last_sequence + 1) {
      ++gaps;
      gap_frames += f.sequence - last_sequence - 1;
    }
    last_sequence = f.sequence;
    decode::SharedDepthFrame shared = std::move(*handle).share();
    if (writer) writer->submit(shared);
    if (recorder) recorder->submit(shared);
    newest = shared;
    hud = {"playing " + path,
           "frame " + std::to_string(order[k]) + "  (" + std::to_string(k + 1) + " of " +
               std::to_string(order.size()) + ")",
           "gaps " + std::to_string(gaps) + " (" + std::to_string(gap_frames) + " camera frames)"};
    refresh();
    shared.reset();
    ++played;
    if (o.loop && k + 1 == order.size() && !signals.stopRequested()) {
      pass_offset += order.back() - order.front() + 1;  // the next pass continues the numbering
      k = std::size_t(-1);                              // the loop's ++k starts the next pass at 0
      wall_pass = std::chrono::steady_clock::now();
      newest.reset();
    }
    ++second_played;
    const double t =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    if (!o.quiet && t - last_print >= 1.0) {
      std::printf(
          "%6.1f s  frame %llu  depth %5.1f fps  played %llu of %zu  gaps %llu (%llu camera "
          "frames)\n",
          t, static_cast<unsigned long long>(f.sequence), double(second_played) / (t - last_print),
          static_cast<unsigned long long>(played), order.size(),
          static_cast<unsigned long long>(gaps), static_cast<unsigned long long>(gap_frames));
      std::fflush(stdout);
      second_played = 0;
      last_print = t;
    }
  }
  newest.reset();
  int code = 0;
  if (Status s = saveScreenshot(o.preview, preview.get()); !s.isOk()) {
    std::fprintf(stderr, "fringe play: %s\n", s.message().c_str());
    code = 1;
  }
  preview.reset();
  if (writer) {
    const auto ws = writer->finish();
    if (!ws.error.empty()) {
      std::fprintf(stderr, "fringe play: writing stopped: %s\n", ws.error.c_str());
      code = 1;
    }
  }
  if (recorder) {
    const auto rs = recorder->finish(stop, "{}");
    std::printf("play: recorded %llu depth frames into %s%s\n",
                static_cast<unsigned long long>(rs.recorded), r.path.c_str(),
                rs.closed_cleanly ? " (closed cleanly)" : "");
    if (!rs.error.empty()) {
      std::fprintf(stderr, "fringe play: recording stopped: %s\n", rs.error.c_str());
      code = 1;
    }
  }
  const double span = double(frames[order.back()].depth->log_time - t0) * 1e-9;
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  std::printf(
      "play: %llu depth frames played, %zu in the recording (%.2f s recorded, played in %.2f s); "
      "%llu gaps (%llu camera "
      "frames "
      "without depth)",
      static_cast<unsigned long long>(played), order.size(), span, took,
      static_cast<unsigned long long>(gaps), static_cast<unsigned long long>(gap_frames));
  for (const auto& [kind, n] : events_by_kind)
    std::printf("; %llu %s event%s", static_cast<unsigned long long>(n), kind.c_str(),
                n == 1 ? "" : "s");
  std::printf("; stopped: %s\n", stop.c_str());
  if (stop != "end of recording" && stop != "preview window closed" && code == 0) code = 130;
  return code;
}

}  // namespace fringe::tools
