// The full calibration against rendered sessions (the slow half of test_calibration_workflow): the
// virtual rig renders a printed board (footprint-integrated, so its corners sit at sub-pixel
// positions) at random poses in front of a camera and projector of known calibration, the real
// detectors and fits run on the images, and what they recover must match the truth. Bounds are
// stated per test; they are a few times the spread seen over seeds, well above the rendering noise
// (read noise 1 grey level, 0.6 px optical blur), so a regression in detection or fitting shows.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <thread>

#include "calibration_fixtures.h"
#include "fringe/decode/calibration.h"
#include "fringe/io/calibration_file.h"
#include "fringe/io/writers.h"
#include "fringe/calibrate/plane_check.h"
#include "fringe/calibrate/session.h"
#include "test_support.h"
#include "fringe/calibrate/virtual_session.h"

namespace fringe::calibrate {
namespace {

using namespace fixtures;  // NOLINT(google-build-using-namespace): the shared set-up

constexpr double kPi = 3.14159265358979323846;

double rotationErrorDegrees(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a * b.transpose()).angle() * 180.0 / kPi;
}

// The whole rig, both projector methods, the file round trip and the plane check.
TEST(CalibrationWorkflow, RecoversTheRigByBothMethods) {
  test::TempDir dir;
  const auto options = standardOptions();
  const auto& truth = options.truth;
  auto camera_session = renderVirtualSession(cameraOnly(24), dir.file("camera"));
  ASSERT_TRUE(camera_session.isOk()) << camera_session.status().message();
  auto images = loadBoardImages(dir.file("camera"));
  ASSERT_TRUE(images.isOk()) << images.status().message();
  auto camera = calibrateCamera(options.board, *images, CalibrationOptions{});
  ASSERT_TRUE(camera.isOk()) << camera.status().message();
  for (const auto& line : camera->summary()) std::printf("%s\n", line.c_str());
  // Camera: 24 views at up to 45 degrees: focal length within 0.1%, principal point within 2 px.
  expectLensNear("camera", camera->rig.camera, truth.camera, 0.001, 2.0, 0.003, 0.01);
  EXPECT_LT(camera->camera.rms_px, 0.08);  // the rendering's corner noise is ~0.03 px
  EXPECT_EQ(camera->camera.views.size(), 24u);

  auto session = renderVirtualSession(options, dir.file("system"));
  ASSERT_TRUE(session.isOk()) << session.status().message();
  struct Bounds {
    ProjectorMethod method;
    double focal, centre_px, tangential, rotation_deg, centre_mm, rms;
  };
  // Local homographies: sub-pixel projector corners over the whole board. The inverse camera:
  // a smaller projected board per view, and a plane that carries the camera's errors.
  // The principal point, the tangential distortion and the rotation trade off (3 px of cx is
  // 0.12 degrees; with the inverse camera, 11 px of cx came with 0.0018 of p2 and 0.35 degrees
  // on one set of poses, the check scan still flat to 0.13 mm and to scale within 0.06%), so
  // their bounds go together.
  for (const Bounds& b :
       {Bounds{ProjectorMethod::kHomography, 0.002, 5.0, 0.001, 0.25, 1.5, 0.08},
        Bounds{ProjectorMethod::kInverseCamera, 0.005, 12.0, 0.003, 0.5, 4.0, 0.16}}) {
    CalibrationOptions co;
    co.method = b.method;
    auto report = calibrateSession(dir.file("system"), session->spec, &camera->rig.camera, co);
    ASSERT_TRUE(report.isOk()) << toString(b.method) << ": " << report.status().message();
    for (const auto& line : report->summary())
      std::printf("%s: %s\n", toString(b.method), line.c_str());
    const auto& rig = report->rig;
    expectLensNear(toString(b.method), rig.projector, truth.projector, b.focal, b.centre_px, 0.01,
                   0.03, b.tangential);
    const double rotation = rotationErrorDegrees(rig.R, truth.R);
    const double centre = (rig.projectorCentre() - truth.projectorCentre()).norm();
    std::printf("%s: rotation %.4f degrees off, projector centre %.2f mm off, stereo %.3f px rms\n",
                toString(b.method), rotation, centre, report->stereo.rms_px);
    EXPECT_LT(rotation, b.rotation_deg);
    EXPECT_LT(centre, b.centre_mm);
    EXPECT_LT(report->stereo.rms_px, b.rms);
    EXPECT_LT(report->projector.rms_px, b.rms);
    // Every rendered view is usable by both methods: the sampler puts the whole projected
    // checker, outer squares too, on the blank strip.
    int projector_views = 0;
    for (const auto& v : report->views) {
      projector_views += v.projector;
      if (!v.projector)
        std::printf("%s: %s left out: %s\n", toString(b.method), v.name.c_str(), v.note.c_str());
    }
    EXPECT_EQ(projector_views, options.views) << toString(b.method);
    EXPECT_FALSE(anyContains(report->warnings, "gamma"))
        << "a linear projector raised the gamma warning";

    // The file round-trips, and the check scan measures the board flat and to scale.
    const std::string file = dir.file(std::string(toString(b.method)) + ".yml");
    ASSERT_TRUE(io::writeCalibration(file, rig).isOk());
    auto read = io::readCalibration(file);
    ASSERT_TRUE(read.isOk()) << read.status().message();
    EXPECT_NEAR(read->projector.fx, rig.projector.fx, 1e-9);
    EXPECT_NEAR(read->camera.distortion[1], rig.camera.distortion[1], 1e-12);
    EXPECT_NEAR((read->T - rig.T).norm(), 0.0, 1e-9);
    EXPECT_NEAR((read->R - rig.R).norm(), 0.0, 1e-9);

    VirtualSessionOptions check_options = options;
    BoardPose pose;
    pose.R = Eigen::AngleAxisd(20.0 * kPi / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
    pose.t = Eigen::Vector3d(0, 0, 800) - pose.R * Eigen::Vector3d(112.5, 87.5, 0);
    auto view = renderCheckView(check_options, pose, dir.file("check"));
    ASSERT_TRUE(view.isOk()) << view.status().message();
    auto check = checkPlane(*read, *view, dir.file("check"), 6.0f);
    ASSERT_TRUE(check.isOk()) << check.status().message();
    std::printf(
        "%s: check: flatness %.3f mm rms (p99 %.3f), scale error %+.3f%%, corners %.3f mm rms, %d "
        "points\n",
        toString(b.method), check->flatness_rms_mm, check->flatness_p99_mm,
        check->scale_error_percent, check->corner_rms_mm, check->points);
    EXPECT_LT(check->flatness_rms_mm, 0.2);
    EXPECT_LT(std::fabs(check->scale_error_percent), 0.15);
    EXPECT_NEAR(check->distance_mm, 800.0, 3.0);
  }
}

// An uncorrected projector gamma makes the decoded coordinates wave at three times the fringe
// frequency; the report says so and points at fringe calibrate response.
TEST(CalibrationWorkflow, AnUncorrectedGammaIsReported) {
  test::TempDir dir;
  auto camera = calibrationTestRig().camera;
  for (const double gamma : {1.0, 2.2}) {
    VirtualSessionOptions o = standardOptions();
    o.views = 4;
    o.projected_checker = false;
    o.photometric.projector_response.gamma = gamma;
    const std::string where = dir.file("gamma-" + std::to_string(gamma));
    auto session = renderVirtualSession(o, where);
    ASSERT_TRUE(session.isOk()) << session.status().message();
    CalibrationOptions co;
    co.projector_fit.recommended_views = 4;
    auto report = calibrateSession(where, session->spec, &camera, co);
    ASSERT_TRUE(report.isOk()) << report.status().message();
    double wave = 0;
    for (const auto& v : report->views) wave = std::max(wave, v.wave_px);
    std::printf("gamma %.1f uncorrected: coordinates wave by up to %.3f px\n", gamma, wave);
    EXPECT_EQ(anyContains(report->warnings, "fringe calibrate response"), gamma != 1.0);
    if (gamma == 1.0)
      EXPECT_LT(wave, 0.02);
    else
      EXPECT_GT(wave, 0.2);
  }
}

// The command line end to end: camera, then projector with its file, then the check scan with
// the result, which passes; a calibration with the baseline 2% long fails the check (exit 3).
TEST(CalibrationWorkflow, TheCommandsCalibrateAndCheckTheVirtualRig) {
  test::TempDir dir;
  auto camera = test::runFringe({"calibrate", "camera", "--virtual", "-o", dir.file("cam.yml")});
  ASSERT_EQ(camera.exit_code, 0) << camera.err;
  auto projector =
      test::runFringe({"calibrate", "projector", "--virtual", "--calib", dir.file("cam.yml"), "-o",
                       dir.file("rig.yml"), "--report", dir.file("rig.json")});
  ASSERT_EQ(projector.exit_code, 0) << projector.err;
  std::printf("%s", projector.out.c_str());
  EXPECT_NE(projector.out.find("the virtual projector's truth"), std::string::npos);
  auto rig = io::readCalibration(dir.file("rig.yml"));
  ASSERT_TRUE(rig.isOk()) << rig.status().message();
  const auto truth = calibrationTestRig();
  EXPECT_NEAR(rig->projector.fx, truth.projector.fx, 0.002 * truth.projector.fx);
  EXPECT_LT((rig->projectorCentre() - truth.projectorCentre()).norm(), 1.5);
  EXPECT_NEAR(rig->camera.fx, truth.camera.fx, 0.001 * truth.camera.fx);  // kept from cam.yml

  auto check = test::runFringe({"calibrate", "check", "--calib", dir.file("rig.yml"), "--virtual",
                                "--max-scale-error", "0.15", "--max-flatness-mm", "0.2"});
  std::printf("%s", check.out.c_str());
  EXPECT_EQ(check.exit_code, 0) << check.out << check.err;
  EXPECT_NE(check.out.find("scale error"), std::string::npos);

  decode::RigCalibration stretched = *rig;
  stretched.T *= 1.02;
  ASSERT_TRUE(io::writeCalibration(dir.file("stretched.yml"), stretched).isOk());
  auto bad = test::runFringe({"calibrate", "check", "--calib", dir.file("stretched.yml"),
                              "--virtual", "--max-scale-error", "0.15"});
  std::printf("%s", bad.out.c_str());
  EXPECT_EQ(bad.exit_code, 3);
  EXPECT_NE(bad.out.find("FAILED: scale error"), std::string::npos) << bad.out;
}

// The live projector session on the virtual rig: each SPACE shows the Gray-code + phase sets
// one after another and writes a session view; session.json is there after every view, and Q
// calibrates from what was captured.
TEST(CalibrationWorkflow, TheLiveProjectorSessionCapturesAndCalibrates) {
  auto display = test::ensureDisplay();
  ASSERT_TRUE(display.isOk()) << display.status().message();
  test::TempDir dir;
  ASSERT_TRUE(io::writeCalibration(dir.file("cam.yml"), calibrationTestRig()).isOk());
  const pid_t child = fork();
  if (child == 0) {
    const int out = ::open(dir.file("out.txt").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(out, 1);
    dup2(out, 2);
    execl(FRINGE_BINARY, "fringe", "calibrate", "projector", "--virtual", "--interactive",
          "--calib", dir.file("cam.yml").c_str(), "-o", dir.file("rig.yml").c_str(),
          "--save-session", dir.file("session").c_str(), "--min-views", "3",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  const std::string window = test::shellOutput(
      "timeout 30 xdotool search --sync --name 'Fringe calibration: projector' | head -1");
  ASSERT_FALSE(window.empty()) << "the camera window never appeared";
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  for (int i = 0; i < 4; ++i) {
    test::shellOutput("xdotool windowfocus --sync " + window + " key space");
    // Wait for the view's session entry before the next press (a capture takes seconds).
    for (int wait = 0; wait < 600; ++wait) {
      auto spec = readSessionSpec(dir.file("session"));
      if (spec.isOk() && int(spec->views.size()) > i) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  test::shellOutput("xdotool windowfocus --sync " + window + " key q");
  int status = 0;
  waitpid(child, &status, 0);
  std::ifstream in(dir.file("out.txt"));
  const std::string out((std::istreambuf_iterator<char>(in)), {});
  std::printf("%s", out.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0);
  auto spec = readSessionSpec(dir.file("session"));
  ASSERT_TRUE(spec.isOk()) << spec.status().message();
  EXPECT_EQ(spec->views.size(), 4u);
  auto rig = io::readCalibration(dir.file("rig.yml"));
  ASSERT_TRUE(rig.isOk()) << rig.status().message();
  EXPECT_NEAR(rig->projector.fx, 1480.0, 0.01 * 1480.0);
  EXPECT_LT((rig->projectorCentre() - calibrationTestRig().projectorCentre()).norm(), 5.0);
}

}  // namespace
}  // namespace fringe::calibrate
