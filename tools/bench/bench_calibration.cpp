// `fringe bench calibrate`: what the calibration's steps cost and how accurate its corners are,
// next to the plain OpenCV detector with its own sub-pixel refinement
// (findChessboardCornersSB with CALIB_CB_ACCURACY), on board views rendered by the virtual rig
// whose true corner positions are known.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <random>

#include "args.h"
#include "commands.h"
#include "fringe/calibrate/session.h"
#include "fringe/calibrate/virtual_session.h"
#include "fringe/core/clock.h"
#include "option_checks.h"

namespace fringe::tools {
namespace {

struct Errors {
  double sum2 = 0;
  int n = 0;
  double rms() const { return n ? std::sqrt(sum2 / n) : 0.0; }
};

void accumulate(Errors& e, const std::vector<cv::Point2f>& found,
                const std::vector<cv::Point2f>& truth) {
  // Orientation-free: each found corner against the nearest true one.
  for (const auto& f : found) {
    double best = 1e18;
    for (const auto& t : truth) best = std::min(best, double((f - t).dot(f - t)));
    e.sum2 += best;
    ++e.n;
  }
}

// What `fringe bench calibrate` renders; ranges in check().
struct CalibrationBenchOptions {
  int views = 12;  // camera views of the board
  std::vector<std::string> check() const {
    std::vector<std::string> problems;
    checkRange(problems, "views", views, 3, 200);
    return problems;
  }
};

}  // namespace

int benchCalibration(int argc, char** argv) {
  ArgParser p(
      "bench calibrate", "[--views N]",
      "Corner detection (Fringe's: OpenCV's classic detector + cornerSubPix + the neighbour\n"
      "check; against OpenCV's findChessboardCornersSB with CALIB_CB_ACCURACY) per view,\n"
      "with the corner error against the rendered truth; the local-homography projector\n"
      "corners per view; the camera lens fit. Views: the virtual rig, the board tilted up to\n"
      "45 degrees, 960x768.");
  CalibrationBenchOptions options;
  p.bind("views", options.views, "N", "camera views to render");
  if (const auto code = parseCommandLine(p, "bench calibrate", argc, argv, false)) return *code;
  if (auto problems = options.check(); !problems.empty())
    return reportFailure("bench calibrate", invalidArgument(joinProblems(problems)));
  std::random_device seed;
  const auto dir =
      std::filesystem::temp_directory_path() / ("fringe-bench-calibrate-" + std::to_string(seed()));
  struct Cleanup {
    std::filesystem::path path;
    ~Cleanup() {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  } cleanup{dir};

  calibrate::VirtualSessionOptions o;
  o.truth = calibrate::calibrationTestRig();
  o.board = *calibrate::parseBoardSpec("checker:9x7:25:blank=200");
  o.photometric.exposure = 0.42;
  o.photometric.camera_blur_pixels = 0.6;
  o.camera_only = true;
  o.room_light = 1.6;
  o.max_tilt_degrees = 45;
  o.views = options.views;
  o.checker.squares_x = 8;
  o.checker.squares_y = 6;
  o.checker.square_px = 40;
  auto session = calibrate::renderVirtualSession(o, dir / "camera");
  if (!session) return reportFailure("bench calibrate", session.status());
  auto images = calibrate::loadBoardImages(dir / "camera");
  if (!images) return reportFailure("bench calibrate", images.status());

  Errors ours, opencv;
  double ours_ms = 0, opencv_ms = 0;
  int ours_found = 0, opencv_found = 0;
  for (std::size_t v = 0; v < images->size(); ++v) {
    std::vector<cv::Point2f> truth;
    const auto& pose = session->poses[v];
    for (const auto& c : o.board.corners()) {
      const Eigen::Vector2d px =
          o.truth.camera.project(pose.R * Eigen::Vector3d(c.x, c.y, c.z) + pose.t);
      truth.emplace_back(float(px.x()), float(px.y()));
    }
    const auto& image = (*images)[v].pixels;
    Stopwatch sw;
    auto found = calibrate::detectBoard(o.board, image.cview());
    ours_ms += sw.lapMs();
    if (found) {
      ++ours_found;
      accumulate(ours, found->image, truth);
    }
    std::vector<cv::Point2f> corners;
    sw.lapMs();
    const bool ok = cv::findChessboardCornersSB(calibrate::asMat(image.cview()), cv::Size(8, 6),
                                                corners, cv::CALIB_CB_ACCURACY);
    opencv_ms += sw.lapMs();
    if (ok) {
      ++opencv_found;
      accumulate(opencv, corners, truth);
    }
  }
  const double n = double(images->size());
  std::printf(
      "corners  Fringe (classic + cornerSubPix + check)  %7.1f ms/view  found %d/%zu  error %.3f "
      "px rms\n",
      ours_ms / n, ours_found, images->size(), ours.rms());
  std::printf(
      "corners  OpenCV findChessboardCornersSB+ACCURACY  %7.1f ms/view  found %d/%zu  error %.3f "
      "px rms\n",
      opencv_ms / n, opencv_found, images->size(), opencv.rms());

  Stopwatch fit_watch;
  auto fit = calibrate::calibrateCamera(o.board, *images, calibrate::CalibrationOptions{});
  const double fit_ms = fit_watch.elapsedMs();
  if (!fit) return reportFailure("bench calibrate", fit.status());
  std::printf(
      "camera   detect + screen + fit, %zu views   %7.1f ms  (%.3f px rms, fx %+.2f px off the "
      "truth)\n",
      images->size(), fit_ms, fit->camera.rms_px, fit->rig.camera.fx - o.truth.camera.fx);

  calibrate::VirtualSessionOptions po = o;
  po.camera_only = false;
  po.views = 3;
  po.max_tilt_degrees = 35;
  auto projector_session = calibrate::renderVirtualSession(po, dir / "projector");
  if (!projector_session) return reportFailure("bench calibrate", projector_session.status());
  calibrate::CalibrationOptions co;
  co.projector_fit.min_views = 3;
  co.projector_fit.recommended_views = 3;
  Stopwatch projector_watch;
  auto report = calibrate::calibrateSession(dir / "projector", projector_session->spec,
                                              &o.truth.camera, co);
  const double projector_ms = projector_watch.elapsedMs();
  if (!report) return reportFailure("bench calibrate", report.status());
  std::printf(
      "projector local homographies, 3 views       %7.1f ms/view  (load + decode 2 x %d frames, 48 "
      "windows of 49x49)\n",
      projector_ms / 3.0, projector_session->spec.columnSet().frameCount());
  return 0;
}

}  // namespace fringe::tools
