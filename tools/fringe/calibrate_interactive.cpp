// The live calibration capture, like the seed's scanner menu: a camera window with the board's
// corners, the coverage so far and what to do next; keys capture, finish or abort. The camera is
// a real one (--camera) or the virtual rig (--virtual --interactive), whose board moves to a new
// random pose after each capture (as a user would move it).
#include <chrono>
#include <cstdio>
#include <deque>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "calibrate_geometry.h"
#include "camera_options.h"
#include "commands.h"
#include "fringe/decode/pattern_set.h"
#include "fringe/io/atomic_file.h"
#include "fringe/io/writers.h"
#include "fringe/render/image_window.h"
#include "fringe/render/projector_window.h"
#include "option_checks.h"

namespace fringe::tools {
namespace {

using calibrate::BoardSpec;

// Where live frames come from. `pattern` (projector-sized, 0..1), when not null, is what the
// projector shows for the frame: a real projector window is driven by the caller.
class LiveSource {
 public:
  virtual ~LiveSource() = default;
  virtual int width() const = 0;
  virtual int height() const = 0;
  // The newest frame, 8-bit grey.
  virtual Result<Image<uint8_t>> next(int pattern) = 0;
  // The board has been captured: a virtual one moves on.
  virtual void captured() {}
};

class CameraLiveSource : public LiveSource {
 public:
  explicit CameraLiveSource(std::unique_ptr<capture::FrameSource> camera)
      : camera_(std::move(camera)) {
    const auto f = camera_->format();
    frame_ = makeFrame(f.width, f.height, f.bit_depth);
  }
  int width() const override { return camera_->format().width; }
  int height() const override { return camera_->format().height; }
  Result<Image<uint8_t>> next(int) override {
    auto got = camera_->read(frame_);
    if (!got) return got.status();
    if (*got != capture::ReadOutcome::kFrame) return ioError("the camera stopped");
    Image<uint8_t> grey(width(), height());
    for (int y = 0; y < height(); ++y) {
      for (int x = 0; x < width(); ++x)
        grey.at(x, y) = frame_.info.bit_depth == 8 ? frame_.pixels8.at(x, y)
                                                   : uint8_t(frame_.pixels16.at(x, y) >> 8);
    }
    return grey;
  }

 private:
  std::unique_ptr<capture::FrameSource> camera_;
  Frame frame_;
};

class VirtualLiveSource : public LiveSource {
 public:
  VirtualLiveSource(calibrate::VirtualSessionOptions options,
                    std::shared_ptr<const std::vector<Image<float>>> patterns)
      : options_(std::move(options)), patterns_(std::move(patterns)) {
    move();
  }
  int width() const override { return options_.truth.camera.width; }
  int height() const override { return options_.truth.camera.height; }
  Result<Image<uint8_t>> next(int pattern) override {
    // A render takes most of a second: the same pose under the same pattern is not redone.
    if (cached_pose_ != index_ || cached_pattern_ != pattern) {
      if (!rig_ || rig_pose_ != index_) {
        auto rig = calibrate::boardRig(options_, pose_, ++frame_);
        if (!rig) return rig.status();
        rig_ = std::move(rig.value());
        rig_pose_ = index_;
      }
      auto frame = calibrate::renderBoardView(
          options_, *rig_, pattern >= 0 ? &(*patterns_)[std::size_t(pattern)] : nullptr);
      if (!frame) return frame.status();
      cached_ = std::move(frame.value());
      cached_pose_ = index_;
      cached_pattern_ = pattern;
    }
    Image<uint8_t> copy(cached_.width(), cached_.height());
    std::copy(cached_.data(), cached_.data() + cached_.pixelCount(), copy.data());
    return copy;
  }
  void captured() override { move(); }

 private:
  void move() {
    auto pose = calibrate::randomBoardPose(options_, options_.seed, index_++, &origin_);
    if (pose) pose_ = *pose;
  }
  calibrate::VirtualSessionOptions options_;
  std::shared_ptr<const std::vector<Image<float>>> patterns_;  // shared with the session
  calibrate::BoardPose pose_;
  cv::Point2i origin_;
  int index_ = 0, frame_ = 0;
  Image<uint8_t> cached_;
  int cached_pose_ = -1, cached_pattern_ = -2;
  std::unique_ptr<capture::VirtualRig> rig_;  // posed at rig_pose_
  int rig_pose_ = -1;
};

// The camera image in grey with the corners, the accepted views' coverage and the HUD.
Image<uint8_t> overlay(const Image<uint8_t>& grey, const Result<calibrate::BoardDetection>& found,
                       const calibrate::CoverageMap& coverage,
                       const std::vector<std::string>& hud) {
  Image<uint8_t> rgb(3 * grey.width(), grey.height());
  cv::Mat out(grey.height(), grey.width(), CV_8UC3, rgb.data());
  cv::cvtColor(calibrate::asMat(grey.cview()), out, cv::COLOR_GRAY2RGB);
  const double cw = double(grey.width()) / coverage.cols,
               ch = double(grey.height()) / coverage.rows;
  for (int r = 0; r < coverage.rows; ++r) {
    for (int c = 0; c < coverage.cols; ++c) {
      if (coverage.counts[std::size_t(r * coverage.cols + c)] == 0) continue;
      const cv::Rect cell(int(c * cw), int(r * ch), int(cw), int(ch));
      cv::Mat roi = out(cell);
      roi = roi * 0.7 + cv::Scalar(0, 60, 0);
    }
  }
  if (found) {
    for (const auto& p : found->image) cv::circle(out, p, 4, cv::Scalar(0, 255, 0), 1, cv::LINE_AA);
  }
  int y = 22;
  for (const auto& line : hud) {
    cv::putText(out, line, cv::Point(10, y), cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 3,
                cv::LINE_AA);
    cv::putText(out, line, cv::Point(10, y), cv::FONT_HERSHEY_SIMPLEX, 0.55,
                cv::Scalar(255, 255, 0), 1, cv::LINE_AA);
    y += 22;
  }
  return rgb;
}

Status writeGrey(const std::filesystem::path& path, const Image<uint8_t>& image) {
  return io::writePng8(path.string(), image.cview(), image.width(), 1);
}

// Frames keep coming while a pattern settles: the projector's latency and the camera's
// exposure must both have passed before a frame shows it.
Result<Image<uint8_t>> settledFrame(LiveSource& source, int pattern, int settle_ms, bool real) {
  if (real) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(settle_ms);
    while (std::chrono::steady_clock::now() < until) {
      auto discard = source.next(pattern);
      if (!discard) return discard.status();
    }
  }
  return source.next(pattern);
}

struct Session {
  std::unique_ptr<LiveSource> source;
  std::unique_ptr<render::ProjectorWindow> projector;
  // What the projector can show; shared with a virtual source, which renders them.
  std::shared_ptr<const std::vector<Image<float>>> patterns;
  int settle_ms = 0;  // LiveCaptureOptions'
  bool real = false;
};

// Opens the camera (or the virtual rig) and, when `patterns` is not empty, the projector.
Result<Session> openSession(ArgParser& p, const LiveCaptureOptions& live,
                            const VirtualRigOptions& virtual_rig, const BoardSpec& board,
                            std::vector<Image<float>> patterns, bool camera_only) {
  Session s;
  s.patterns = std::make_shared<const std::vector<Image<float>>>(std::move(patterns));
  const bool real = !live.camera.camera.empty();
  if (real) FRINGE_RETURN_IF_ERROR(applyCameraConfig(p));  // into `live`, through the parser
  if (auto problems = live.check(); !problems.empty())
    return invalidArgument(joinProblems(problems));
  s.settle_ms = live.settle_ms;
  if (real) {
    auto camera = openCamera(live.camera, 1, 0);
    if (!camera) return camera.status();
    s.source = std::make_unique<CameraLiveSource>(std::move(camera.value()));
    s.real = true;
    if (!s.patterns->empty()) {
      std::vector<Image<uint8_t>> images = decode::quantizePatterns(*s.patterns);
      render::ProjectorOptions po;
      po.monitor = live.monitor;
      po.fullscreen = !live.windowed;
      auto window = render::ProjectorWindow::open(images, po);
      if (!window) return window.status();
      s.projector = std::move(window.value());
    }
  } else {
    auto vo = virtualSessionFrom(virtual_rig, board, camera_only);
    if (!vo) return vo.status();
    s.source = std::make_unique<VirtualLiveSource>(*vo, s.patterns);
  }
  return s;
}

Status show(Session& s, int pattern) {
  if (s.projector) {
    auto flip = s.projector->present(pattern);
    if (!flip) return flip.status();
  }
  return Status::ok();
}

// The shared loop: preview until a key; `capture` handles SPACE with the current frame and says
// what happened. Returns when Q/Enter (ok) or Escape/close (aborted).
Status interactiveLoop(Session& s, const BoardSpec& board, const std::string& title,
                       int preview_pattern, const calibrate::CoverageMap* coverage,
                       const std::function<Result<std::string>(const Image<uint8_t>&)>& capture,
                       const std::function<std::string()>& progress) {
  auto window = render::ImageWindow::open(s.source->width(), s.source->height(), title);
  if (!window) return window.status();
  std::string message = "SPACE: capture this view   Q: finish and calibrate   ESC: abort";
  FRINGE_RETURN_IF_ERROR(show(s, preview_pattern));
  std::printf("%s: %s\n", title.c_str(), message.c_str());
  std::fflush(stdout);
  std::deque<int> pending;
  for (;;) {
    auto frame = s.source->next(preview_pattern);
    if (!frame) return frame.status();
    calibrate::BoardSpec quick = board;
    auto found = calibrate::detectBoard(quick, frame->cview(), /*thorough=*/false);
    std::vector<std::string> hud = {progress(), message,
                                    found ? std::to_string(found->image.size()) + " corners in view"
                                          : std::string("board not found")};
    const Image<uint8_t> shown = overlay(*frame, found, *coverage, hud);
    (*window)->show(shown.cview());
    if ((*window)->closeRequested())
      return invalidArgument("the window was closed: aborted, nothing calibrated");
    for (int key : (*window)->takeKeys()) pending.push_back(key);
    // One capture per frame: a second press must see the board where it is now, not the frame
    // the first one took.
    while (!pending.empty()) {
      const int key = pending.front();
      pending.pop_front();
      if (key == 27) return invalidArgument("aborted (Escape), nothing calibrated");
      if (key == 'q' || key == '\n') return Status::ok();
      if (key == ' ' || key == 'c') {
        auto outcome = capture(*frame);
        if (!outcome) return outcome.status();
        message = *outcome;
        std::printf("%s: %s\n", title.c_str(), message.c_str());
        std::fflush(stdout);
        s.source->captured();
        FRINGE_RETURN_IF_ERROR(show(s, preview_pattern));
        break;
      }
    }
  }
}

}  // namespace

std::vector<std::string> LiveCaptureOptions::check() const {
  std::vector<std::string> problems;
  checkRange(problems, "settle-ms", settle_ms, 0, 10000);
  checkRange(problems, "monitor", monitor, 0, 16);
  if (!camera.camera.empty())
    for (auto& problem : camera.check()) problems.push_back(std::move(problem));
  return problems;
}

void addInteractiveOptions(ArgParser& p, LiveCaptureOptions& o) {
  addCameraOptions(p, o.camera);
  p.flag(
      "interactive",
      "with --virtual: the live window on the virtual rig (try the capture flow without hardware)");
  p.bind("monitor", o.monitor, "N", "live: the projector's monitor (fringe monitors)");
  p.bindFlag("windowed", o.windowed, "live: the projector in a window instead of fullscreen");
  p.bind("settle-ms", o.settle_ms, "MS",
         "live: wait after each pattern change before taking a frame");
}

Status captureCameraViews(ArgParser& p, const LiveCaptureOptions& live,
                          const VirtualRigOptions& virtual_rig, const BoardSpec& board,
                          const calibrate::ViewScreenOptions& screen,
                          const std::filesystem::path& dir) {
  FRINGE_RETURN_IF_ERROR(io::prepareOutputDirectory(dir.string()));
  auto session = openSession(p, live, virtual_rig, board, {}, true);
  if (!session) return session.status();
  calibrate::ViewScreener screener(session->source->width(), session->source->height(), screen);
  int attempts = 0;
  auto capture = [&](const Image<uint8_t>& frame) -> Result<std::string> {
    char name[32];
    std::snprintf(name, sizeof(name), "view-%02d", ++attempts);
    auto found = calibrate::detectBoard(board, frame.cview());
    if (!found) return std::string(name) + " not kept: " + found.status().message();
    const std::string verdict = screener.offer(name, *found);
    if (!verdict.empty()) return std::string(name) + " not kept: " + verdict;
    FRINGE_RETURN_IF_ERROR(writeGrey(dir / (std::string(name) + ".png"), frame));
    return std::string(name) + " kept";
  };
  auto progress = [&] {
    char line[160];
    std::snprintf(line, sizeof(line), "%d views kept (10-20 recommended), coverage %.0f%%",
                  screener.accepted(), 100.0 * screener.coverage().fraction());
    return std::string(line);
  };
  return interactiveLoop(*session, board, "Fringe calibration: camera", -1, &screener.coverage(),
                         capture, progress);
}

Status captureProjectorSession(ArgParser& p, const LiveCaptureOptions& live,
                               const VirtualRigOptions& virtual_rig, const BoardSpec& board,
                               calibrate::ProjectorMethod method,
                               const std::filesystem::path& dir) {
  FRINGE_RETURN_IF_ERROR(io::prepareOutputDirectory(dir.string()));
  calibrate::SessionSpec spec;
  spec.board = board;
  // The projector's size: the virtual rig's, or the monitor's.
  calibrate::VirtualSessionOptions virtual_options;
  if (!live.camera.camera.empty()) {
    auto monitors = render::listMonitors();
    if (!monitors) return monitors.status();
    if (auto problems = live.check(); !problems.empty())
      return invalidArgument(joinProblems(problems));
    if (live.monitor >= int(monitors->size()))
      return invalidArgument("there is no monitor " + std::to_string(live.monitor) +
                             " (fringe monitors lists them)");
    spec.projector_width = (*monitors)[std::size_t(live.monitor)].width;
    spec.projector_height = (*monitors)[std::size_t(live.monitor)].height;
  } else {
    auto vo = virtualSessionFrom(virtual_rig, board, false);
    if (!vo) return vo.status();
    spec.projector_width = vo->truth.projector.width;
    spec.projector_height = vo->truth.projector.height;
  }
  spec.checker.squares_x = 8;
  spec.checker.squares_y = 6;
  spec.checker.square_px = std::max(8, spec.projector_height / 20);
  const cv::Point2i origin((spec.projector_width - spec.checker.widthPx()) / 2,
                           (spec.projector_height - spec.checker.heightPx()) / 2);
  // Patterns: 0 white, 1 black, 2 the checker, then the column and row sets.
  std::vector<Image<float>> patterns;
  Image<float> white(spec.projector_width, spec.projector_height),
      black(spec.projector_width, spec.projector_height);
  white.fill(1.0f);
  black.fill(0.0f);
  patterns.push_back(std::move(white));
  patterns.push_back(std::move(black));
  calibrate::ProjectedChecker checker = spec.checker;
  checker.origin = origin;
  patterns.push_back(
      calibrate::drawProjectedChecker(checker, spec.projector_width, spec.projector_height));
  const bool homography = method == calibrate::ProjectorMethod::kHomography;
  const auto columns = spec.columnSet(), rows = spec.rowSet();
  if (homography) {
    for (auto* set : {&columns, &rows}) {
      auto frames = decode::generatePatternSet(*set);
      if (!frames) return frames.status();
      for (auto& f : *frames) patterns.push_back(std::move(f));
    }
  }
  auto session = openSession(p, live, virtual_rig, board, std::move(patterns), false);
  if (!session) return session.status();
  calibrate::CoverageMap coverage(session->source->width(), session->source->height());
  int views = 0;
  auto capture = [&](const Image<uint8_t>& frame) -> Result<std::string> {
    char name[32];
    std::snprintf(name, sizeof(name), "view-%02d", views + 1);
    auto found = calibrate::detectBoard(board, frame.cview());
    if (!found) return std::string(name) + " not kept: " + found.status().message();
    const auto view_dir = dir / name;
    FRINGE_RETURN_IF_ERROR(io::prepareOutputDirectory(view_dir.string()));
    FRINGE_RETURN_IF_ERROR(writeGrey(view_dir / "board.png", frame));
    auto shoot = [&](int pattern, const std::string& file) -> Status {
      FRINGE_RETURN_IF_ERROR(show(*session, pattern));
      auto shot = settledFrame(*session->source, pattern, session->settle_ms, session->real);
      if (!shot) return shot.status();
      return writeGrey(view_dir / file, *shot);
    };
    if (!homography) {
      FRINGE_RETURN_IF_ERROR(shoot(1, "black.png"));
      FRINGE_RETURN_IF_ERROR(shoot(2, "checker.png"));
    } else {
      int index = 3;
      for (int k = 0; k < columns.frameCount(); ++k)
        FRINGE_RETURN_IF_ERROR(shoot(index++, calibrate::structuredLightFile(columns, true, k)));
      for (int k = 0; k < rows.frameCount(); ++k)
        FRINGE_RETURN_IF_ERROR(shoot(index++, calibrate::structuredLightFile(rows, false, k)));
    }
    spec.views.push_back({name, origin});
    FRINGE_RETURN_IF_ERROR(calibrate::writeSessionSpec(dir, spec));
    coverage.add(found->image);
    ++views;
    return std::string(name) + " captured (" + std::to_string(found->image.size()) + " corners)";
  };
  auto progress = [&] {
    return std::to_string(views) + " views captured (10-15 recommended), " +
           calibrate::toString(method);
  };
  FRINGE_RETURN_IF_ERROR(interactiveLoop(*session, board, "Fringe calibration: projector", 0,
                                         &coverage, capture, progress));
  if (views == 0) return badInput("no views were captured");
  return Status::ok();
}

}  // namespace fringe::tools
