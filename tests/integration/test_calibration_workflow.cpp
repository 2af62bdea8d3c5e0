// The calibration workflow against rendered sessions: the virtual rig renders a printed board
// at random poses with a known camera and projector, the real detectors and fits run on the
// images, and the recovered calibration must match the truth.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "fringe/core/clock.h"
#include "fringe/decode/calibration.h"
#include "session.h"
#include "test_support.h"
#include "virtual_session.h"

namespace fringe::calibration {
namespace {

VirtualSessionOptions standardOptions() {
  VirtualSessionOptions o;
  o.truth = calibrationTestRig();
  o.board = *parseBoardSpec("checker:9x7:25:blank=200");
  o.photometric.exposure = 0.42;
  o.photometric.read_noise = 1.0;
  o.photometric.camera_blur_pixels = std::getenv("CBLUR") ? std::atof(std::getenv("CBLUR")) : 0.6;
  o.photometric.projector_blur_pixels = std::getenv("PBLUR") ? std::atof(std::getenv("PBLUR")) : 0.8;
  o.views = 12;
  o.photometric.projector_response.gamma = std::getenv("GAMMA") ? std::atof(std::getenv("GAMMA")) : 1.0;
  o.checker.squares_x = 8;
  o.checker.squares_y = 6;
  o.checker.square_px = 40;
  return o;
}

void printLens(const char* what, const decode::LensModel& got, const decode::LensModel& truth) {
  std::printf("%s: fx %.3f (true %.3f) fy %.3f (%.3f) cx %.3f (%.3f) cy %.3f (%.3f) k1 %.5f (%.5f) k2 %.5f (%.5f) p1 %.6f p2 %.6f\n",
              what, got.fx, truth.fx, got.fy, truth.fy, got.cx, truth.cx, got.cy, truth.cy, got.distortion[0],
              truth.distortion[0], got.distortion[1], truth.distortion[1], got.distortion[2], got.distortion[3]);
}

TEST(CalibrationWorkflow, Experiment) {
  fringe::test::TempDir dir;
  const auto options = standardOptions();
  Stopwatch watch;
  auto camera_options = options;
  camera_options.camera_only = true;
  camera_options.room_light = 1.6;
  camera_options.views = 24;
  camera_options.max_tilt_degrees = std::getenv("TILT") ? std::atof(std::getenv("TILT")) : 45;
  auto camera_session = renderVirtualSession(camera_options, dir.file("camera"));
  ASSERT_TRUE(camera_session.isOk()) << camera_session.status().message();
  std::printf("rendered camera views in %.1f s\n", watch.lapMs() / 1000);
  auto images = loadBoardImages(dir.file("camera"));
  ASSERT_TRUE(images.isOk());
  for (std::size_t v = 0; v < images->size(); ++v) {
    auto det = detectBoard(options.board, (*images)[v].pixels.cview());
    if (!det) continue;
    const auto& pose = camera_session->poses[v];
    double ex = 0, ey = 0, e2 = 0, emax = 0;
    for (std::size_t k = 0; k < det->image.size(); ++k) {
      const auto& o = det->object[k];
      const Eigen::Vector2d p = options.truth.camera.project(pose.R * Eigen::Vector3d(o.x, o.y, o.z) + pose.t);
      const double dx = det->image[k].x - p.x(), dy = det->image[k].y - p.y();
      ex += dx; ey += dy; e2 += dx * dx + dy * dy; emax = std::max(emax, std::hypot(dx, dy));
    }
    const double n = double(det->image.size());
    const Eigen::Vector3d normal = pose.R.col(2);
    std::printf("view %zu: corner error mean %.3f,%.3f rms %.3f max %.3f; tilt %.1f deg; blur %.2f\n", v, ex / n, ey / n,
                std::sqrt(e2 / n), emax, std::acos(std::fabs(normal.z())) * 180 / M_PI, det->sharpness);
  }
  auto camera_report = calibrateCamera(options.board, *images, CalibrationOptions{});
  ASSERT_TRUE(camera_report.isOk()) << camera_report.status().message();
  for (const auto& line : camera_report->summary()) std::printf("%s\n", line.c_str());
  printLens("camera", camera_report->rig.camera, options.truth.camera);
  std::printf("calibrated camera in %.1f s\n", watch.lapMs() / 1000);
  if (std::getenv("KEEP")) { std::system(("cp -r " + dir.path() + " /tmp/keep").c_str()); }
  if (std::getenv("CAMERA_ONLY")) return;
  auto session = renderVirtualSession(options, dir.path());
  ASSERT_TRUE(session.isOk()) << session.status().message();
  std::printf("rendered in %.1f s\n", watch.lapMs() / 1000);
  for (std::size_t v = 0; v < session->poses.size(); ++v) {
    const auto vd = dir.file(session->spec.views[v].name);
    auto lit = loadGrey8(vd + "/checker.png");
    auto black = loadGrey8(vd + "/black.png");
    Image<uint8_t> diff(lit->width(), lit->height());
    for (int y = 0; y < lit->height(); ++y)
      for (int x = 0; x < lit->width(); ++x) diff.at(x, y) = uint8_t(std::max(0, lit->at(x, y) - black->at(x, y)));
    ProjectedChecker checker = options.checker;
    checker.origin = session->spec.views[v].checker_origin;
    auto found = detectProjectedChecker(checker, diff.cview());
    if (!found) { std::printf("view %zu: no checker\n", v); continue; }
    const auto& pose = session->poses[v];
    const auto& rig = options.truth;
    const Eigen::Vector3d normal = pose.R.col(2), C = rig.projectorCentre();
    double e2 = 0, emax = 0, ex = 0, ey = 0;
    const auto pc = checker.corners();
    for (std::size_t k = 0; k < pc.size(); ++k) {
      const Eigen::Vector2d n = rig.projector.pixelToNormalised(Eigen::Vector2d(pc[k].x, pc[k].y));
      const Eigen::Vector3d d = rig.R.transpose() * Eigen::Vector3d(n.x(), n.y(), 1.0);
      const double sdist = normal.dot(pose.t - C) / normal.dot(d);
      const Eigen::Vector2d p = rig.camera.project(C + sdist * d);
      const double dx = (*found)[k].x - p.x(), dy = (*found)[k].y - p.y();
      ex += dx; ey += dy; e2 += dx * dx + dy * dy; emax = std::max(emax, std::hypot(dx, dy));
    }
    const double cnt = double(pc.size());
    std::printf("view %zu projected: mean %.3f,%.3f rms %.3f max %.3f\n", v, ex / cnt, ey / cnt, std::sqrt(e2 / cnt), emax);
  }
  for (auto method : {ProjectorMethod::kHomography, ProjectorMethod::kInverseCamera}) {
    CalibrationOptions co;
    co.method = method;
    if (std::getenv("CORRECT")) co.response.gamma = std::atof(std::getenv("GAMMA"));
    auto report = calibrateSession(dir.path(), session->spec, &camera_report->rig.camera, co);
    ASSERT_TRUE(report.isOk()) << report.status().message();
    std::printf("calibrated in %.1f s\n", watch.lapMs() / 1000);
    for (const auto& line : report->summary()) std::printf("%s\n", line.c_str());
    if (method == ProjectorMethod::kHomography && std::getenv("DEBUG6")) {
      auto board_image = loadGrey8(dir.file("view-06/board.png"));
      auto det = detectBoard(options.board, board_image->cview());
      const auto& pose = session->poses[5];
      for (std::size_t k = 0; k < det->image.size(); ++k) {
        const auto& o = det->object[k];
        const Eigen::Vector3d X = pose.R * Eigen::Vector3d(o.x, o.y, o.z) + pose.t;
        const Eigen::Vector2d pc = options.truth.camera.project(X);
        const Eigen::Vector2d pp = options.truth.projector.project(options.truth.R * X + options.truth.T);
        std::printf("corner %zu cam %.2f,%.2f (true %.2f,%.2f) proj true %.2f,%.2f\n", k, det->image[k].x, det->image[k].y, pc.x(), pc.y(), pp.x(), pp.y());
      }
    }
    printLens("camera", report->rig.camera, options.truth.camera);
    printLens("projector", report->rig.projector, options.truth.projector);
    const Eigen::Vector3d c = report->rig.projectorCentre();
    const Eigen::Vector3d tc = options.truth.projectorCentre();
    const double angle = Eigen::AngleAxisd(report->rig.R * options.truth.R.transpose()).angle() * 180 / M_PI;
    std::printf("centre %.2f %.2f %.2f (true %.2f %.2f %.2f), rotation off by %.4f deg\n", c.x(), c.y(), c.z(), tc.x(),
                tc.y(), tc.z(), angle);
  }
}

}  // namespace
}  // namespace fringe::calibration
