// `fringe calibrate check`: a calibration judged by scanning the flat board with it — the
// decoded surface's flatness and the printed corners' scale error (calibrate/plane_check.h).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "args.h"
#include "calibrate_geometry.h"
#include "commands.h"
#include "fringe/calibrate/board.h"
#include "fringe/calibrate/plane_check.h"
#include "fringe/calibrate/session.h"
#include "fringe/calibrate/virtual_session.h"
#include "fringe/io/calibration_file.h"
#include "option_checks.h"

namespace fringe::tools {
namespace {

using calibrate::BoardSpec;

// What `fringe calibrate check` is told besides --board.
struct CheckOptions {
  std::string calib;
  std::string view;            // a view folder
  std::string session;         // the view's session; "": the view's parent folder
  bool virtual_board = false;  // --virtual
  double distance_mm = 800;    // virtual: the board's
  double tilt_degrees = 20;    // virtual: about the vertical axis
  std::optional<double> max_flatness_mm, max_scale_error_percent;  // exit 3 beyond these

  // The board's pose counts only with --virtual.
  std::vector<std::string> check() const {
    std::vector<std::string> problems;
    if (virtual_board && !(distance_mm >= 200 && distance_mm <= 5000))
      problems.push_back("the board's distance must be 200..5000 mm");
    if (virtual_board && !(tilt_degrees >= -60 && tilt_degrees <= 60))
      problems.push_back("the board's tilt must be -60..60 degrees");
    if (max_flatness_mm && !(*max_flatness_mm >= 0 && *max_flatness_mm <= 1000))
      problems.push_back("the flatness limit must be 0..1000 mm");
    if (max_scale_error_percent &&
        !(*max_scale_error_percent >= 0 && *max_scale_error_percent <= 100))
      problems.push_back("the scale error limit must be 0..100%");
    return problems;
  }
};

}  // namespace

int runCalibrateCheck(int argc, char** argv) {
  ArgParser p(
      "calibrate check", "--calib FILE (--view DIR | --virtual) [options]",
      "Scans the flat board with the calibration and reports what it measures: the decoded\n"
      "surface's flatness about a fitted plane, and the scale error of the printed corners put\n"
      "on that surface (their spacing against the square size). A good calibration gives a\n"
      "flatness near the depth noise and a scale error under 0.1%. --view DIR holds board.png\n"
      "and the column Gray-code + phase set (a session view, or fringe calibrate patterns).");
  CheckOptions o;
  p.bind("calib", o.calib, "FILE", "the calibration to check");
  addBoardOptions(p);
  p.bind("view", o.view, "DIR", "a view folder: board.png and col-*.png");
  p.bind("session", o.session, "DIR",
         "the session the view belongs to (its session.json gives the period)");
  p.bindFlag(
      "virtual", o.virtual_board,
      "render the board in front of the virtual rig (whose truth the calibration should match)");
  p.bind("distance", o.distance_mm, "MM", "virtual: the board's distance");
  p.bind("tilt", o.tilt_degrees, "DEG", "virtual: the board's tilt about the vertical axis");
  p.bindWith("max-flatness-mm", "MM", "exit 3 when the flatness rms is worse", "",
             [&o](const std::string& text) {
               return parseInto("max-flatness-mm", text, o.max_flatness_mm);
             });
  p.bindWith("max-scale-error", "PERCENT", "exit 3 when the scale error is worse", "",
             [&o](const std::string& text) {
               return parseInto("max-scale-error", text, o.max_scale_error_percent);
             });
  if (const auto code = parseCommandLine(p, "calibrate check", argc, argv, false)) return *code;
  const char* command = "calibrate check";
  if (o.calib.empty()) return reportFailure(command, invalidArgument("missing --calib FILE"));
  if (const auto problems = o.check(); !problems.empty())
    return reportFailure(command, invalidArgument(joinProblems(problems)));
  auto rig = io::readCalibration(o.calib);
  if (!rig) return reportFailure(command, rig.status());
  auto board = boardFrom(p);
  if (!board) return reportFailure(command, board.status());
  if (int(!o.view.empty()) + int(o.virtual_board) != 1)
    return reportFailure(command, invalidArgument("give one source: --view DIR or --virtual"));
  calibrate::SessionSpec spec;
  spec.board = *board;
  spec.projector_width = rig->projector.width;
  spec.projector_height = rig->projector.height;
  ScratchDir scratch;
  std::filesystem::path view_dir;
  if (!o.view.empty()) {
    view_dir = o.view;
    const std::filesystem::path session =
        o.session.empty() ? view_dir.parent_path() : std::filesystem::path(o.session);
    if (std::filesystem::exists(session / "session.json")) {
      auto read = calibrate::readSessionSpec(session);
      if (!read) return reportFailure(command, read.status());
      spec.period = read->period;
    }
  } else {
    auto vo = virtualSessionFrom(VirtualRigOptions{}, *board, false);
    if (!vo) return reportFailure(command, vo.status());
    vo->views = 1;
    vo->projected_checker = false;
    vo->distance_min = vo->distance_max = o.distance_mm;
    vo->max_tilt_degrees = 0;
    vo->parallel_views = true;
    // A fixed, tilted pose: turned about the vertical axis, centred on the camera's axis.
    const auto& b = vo->board;
    calibrate::BoardPose pose;
    pose.R =
        Eigen::AngleAxisd(o.tilt_degrees * 3.14159265358979323846 / 180.0, Eigen::Vector3d::UnitY())
            .toRotationMatrix();
    pose.t = Eigen::Vector3d(0, 0, o.distance_mm) -
             pose.R * Eigen::Vector3d(0.5 * b.patternWidthMm(), 0.5 * b.patternHeightMm(), 0);
    auto written = calibrate::renderCheckView(*vo, pose, scratch.path());
    if (!written) return reportFailure(command, written.status());
    view_dir = scratch.path();
    spec.period = vo->period;
  }
  auto check = calibrate::checkPlane(*rig, spec, view_dir, 6.0f);
  if (!check) return reportFailure(command, check.status());
  std::printf(
      "calibrate check: %d points on the board at %.1f mm, tilted %.1f degrees: flatness %.3f mm "
      "rms "
      "(99%% within %.3f mm)\n",
      check->points, check->distance_mm, check->tilt_degrees, check->flatness_rms_mm,
      check->flatness_p99_mm);
  std::printf(
      "calibrate check: %d corners put on the scanned plane: scale error %+.3f%%, corners %.3f mm "
      "rms off "
      "the printed grid\n",
      check->corners, check->scale_error_percent, check->corner_rms_mm);
  int code = 0;
  if (o.max_flatness_mm && check->flatness_rms_mm > *o.max_flatness_mm) {
    std::printf("calibrate check: FAILED: flatness %.3f mm rms is over %.3f mm\n",
                check->flatness_rms_mm, *o.max_flatness_mm);
    code = 3;
  }
  if (o.max_scale_error_percent &&
      std::fabs(check->scale_error_percent) > *o.max_scale_error_percent) {
    std::printf("calibrate check: FAILED: scale error %+.3f%% is over %.3f%%\n",
                check->scale_error_percent, *o.max_scale_error_percent);
    code = 3;
  }
  return code;
}

}  // namespace fringe::tools
