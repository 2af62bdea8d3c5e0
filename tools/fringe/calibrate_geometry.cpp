// `fringe calibrate board|camera|projector|system|check`: the rig's geometry from board views
// (calibrate/). Offline from folders, rendered by the virtual rig (--virtual), or
// captured live (--camera, calibrate_interactive.cpp). Every run prints the per-view errors,
// the coverage maps and warnings that say what to do, and can write them as JSON (--report).
#include "calibrate_geometry.h"

#include <cstdio>
#include <filesystem>
#include <random>
#include <sstream>

#include "args.h"
#include "fringe/calibrate/board.h"
#include "commands.h"
#include "fringe/io/atomic_file.h"
#include "fringe/io/calibration_file.h"
#include "fringe/io/writers.h"
#include "fringe/calibrate/plane_check.h"
#include "fringe/calibrate/session.h"
#include "fringe/calibrate/virtual_session.h"

namespace fringe::tools {
namespace {

using calibrate::BoardSpec;
using calibrate::CalibrationOptions;
using calibrate::CalibrationReport;

constexpr const char* kVirtualBoard = "checker:9x7:25:blank=200";

// A folder for a rendered session that nobody asked to keep: removed when done.
class ScratchDir {
 public:
  ScratchDir() {
    std::random_device seed;
    path_ = std::filesystem::temp_directory_path() / ("fringe-calibrate-" + std::to_string(seed()));
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

std::vector<std::string> splitList(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) items.push_back(item);
  return items;
}

void printReport(const char* command, const CalibrationReport& report) {
  for (const auto& line : report.summary())
    std::printf("calibrate %s: %s\n", command, line.c_str());
}

Status writeReport(const ArgParser& p, const CalibrationReport& report) {
  if (!p.has("report")) return Status::ok();
  return io::writeFileAtomically(*p.get("report"), report.json());
}

}  // namespace

void addBoardOptions(ArgParser& p) {
  p.option("board", "SPEC",
           "the printed board: checker:CxR:SQUARE_MM or charuco:CxR:SQUARE_MM:MARKER_MM[:DICT], C "
           "x R squares, "
           "optionally :blank=MM (the white strip the inverse-camera method projects onto)",
           std::string(kVirtualBoard) + " with --virtual");
}

void addFitOptions(ArgParser& p) {
  p.option("report", "FILE", "also write the report (per-view errors, coverage, warnings) as JSON");
  p.option("exclude", "VIEW,...", "leave these views out (names as the report gives them)");
  p.flag(
      "fit-k3",
      "fit the sixth-order radial term k3 too (wide-angle lenses with views reaching the corners)");
  p.option("max-blur", "PX",
           "reject views whose board edges are blurred wider than this (Gaussian sigma)", "2");
  p.option("min-views", "N", "refuse to fit a lens with fewer views", "3");
}

void addVirtualOptions(ArgParser& p) {
  p.flag("virtual",
         "render the views with the virtual rig (a known camera and projector) instead of reading "
         "them");
  p.option("views", "N", "virtual: board poses to render", "24 camera, 12 projector");
  p.option("seed", "N", "virtual: pose and noise seed", "7");
  p.option("virtual-gamma", "G", "virtual: the projector's gamma (1 = linear)", "1");
  p.option("noise", "SIGMA", "virtual: camera read noise, 8-bit grey levels", "1");
  p.option("save-session", "DIR",
           "virtual: keep the rendered views in DIR (otherwise a temporary folder)");
}

Result<BoardSpec> boardFrom(const ArgParser& p) {
  if (!p.has("board")) {
    if (p.has("virtual")) return calibrate::parseBoardSpec(kVirtualBoard);
    return invalidArgument("missing --board SPEC (the printed board, e.g. checker:9x7:25)");
  }
  return calibrate::parseBoardSpec(*p.get("board"));
}

Result<CalibrationOptions> fitOptionsFrom(const ArgParser& p) {
  CalibrationOptions o;
  if (p.has("exclude")) o.exclude = splitList(*p.get("exclude"));
  o.camera_fit.fit_k3 = o.projector_fit.fit_k3 = p.has("fit-k3");
  auto blur = p.getDouble("max-blur", 2.0, 0.1, 50.0);
  if (!blur) return blur.status();
  o.screen.max_blur_px = *blur;
  auto min_views = p.getInt("min-views", 3, 2, 1000);
  if (!min_views) return min_views.status();
  o.camera_fit.min_views = o.projector_fit.min_views = *min_views;
  if (p.has("method")) {
    auto method = p.getChoice("method", "homography", {"homography", "inverse-camera"});
    if (!method) return method.status();
    o.method = *method == "homography" ? calibrate::ProjectorMethod::kHomography
                                       : calibrate::ProjectorMethod::kInverseCamera;
  }
  return o;
}

Result<calibrate::VirtualSessionOptions> virtualOptionsFrom(const ArgParser& p,
                                                              const BoardSpec& board,
                                                              bool camera_only) {
  calibrate::VirtualSessionOptions o;
  o.truth = calibrate::calibrationTestRig();
  o.board = board;
  o.camera_only = camera_only;
  o.views = camera_only ? 24 : 12;
  o.max_tilt_degrees = camera_only ? 45 : 35;
  o.room_light = 1.6;
  o.photometric.exposure = 0.42;
  o.photometric.camera_blur_pixels = 0.6;  // optics; also what keeps projected edges from aliasing
  o.checker.squares_x = 8;
  o.checker.squares_y = 6;
  o.checker.square_px = 40;
  auto views = p.getInt("views", o.views, 1, 500);
  auto seed = p.getInt("seed", 7, 0, 1 << 30);
  auto gamma = p.getDouble("virtual-gamma", 1.0, 0.2, 5.0);
  auto noise = p.getDouble("noise", 1.0, 0.0, 50.0);
  for (const Status* s : {&views.status(), &seed.status(), &gamma.status(), &noise.status()})
    if (!s->isOk()) return *s;
  o.views = *views;
  o.seed = uint32_t(*seed);
  o.photometric.projector_response.gamma = *gamma;
  o.photometric.read_noise = *noise;
  o.projected_checker = board.blank_mm > 0;
  return o;
}

int runCalibrateBoard(int argc, char** argv) {
  ArgParser p(
      "calibrate board", "--board SPEC -o FILE.png [--dpi N]",
      "Writes the board to print: the pattern, the blank strip if the spec has one, and a white\n"
      "border. Print it at 100% scale on a flat, rigid backing, then measure a square with a\n"
      "ruler and give that size in --board: the calibration's scale is the square size.");
  addBoardOptions(p);
  p.option("output", "FILE", "PNG to write");
  p.alias('o', "output");
  p.option("dpi", "N", "printer resolution", "300");
  p.option("margin-mm", "MM", "white border round the pattern", "15");
  if (const auto code = parseCommandLine(p, "calibrate board", argc, argv, false)) return *code;
  const char* command = "calibrate board";
  auto board = boardFrom(p);
  if (!board) return reportFailure(command, board.status());
  auto dpi = p.getDouble("dpi", 300, 50, 2400);
  auto margin = p.getDouble("margin-mm", 15, 0, 200);
  if (!dpi) return reportFailure(command, dpi.status());
  if (!margin) return reportFailure(command, margin.status());
  if (!p.has("output")) return reportFailure(command, invalidArgument("missing -o FILE.png"));
  // Whole pixels per square, so the printed squares are all alike; margins and strip rounded.
  const double square_px = std::max(1.0, std::round(board->square_mm * *dpi / 25.4));
  const double mm_per_pixel = board->square_mm / square_px;
  BoardSpec rounded = *board;
  rounded.blank_mm = std::round(board->blank_mm / mm_per_pixel) * mm_per_pixel;
  auto sheet = calibrate::drawSheet(rounded, mm_per_pixel,
                                      std::round(*margin / mm_per_pixel) * mm_per_pixel);
  if (!sheet) return reportFailure(command, sheet.status());
  const Status written =
      io::writePng8(*p.get("output"), sheet->pixels.cview(), sheet->pixels.width(), 1);
  if (!written.isOk()) return reportFailure(command, written);
  std::printf(
      "calibrate board: wrote %s: %dx%d pixels, %.1f x %.1f mm at %.2f dpi (%g mm squares of %.0f "
      "px)\n",
      p.get("output")->c_str(), sheet->pixels.width(), sheet->pixels.height(),
      sheet->pixels.width() * mm_per_pixel, sheet->pixels.height() * mm_per_pixel,
      25.4 / mm_per_pixel, board->square_mm, square_px);
  std::printf(
      "calibrate board: print at 100%% scale (no \"fit to page\"), glue it flat, measure a square, "
      "and pass "
      "that size: --board %s\n",
      board->toString().c_str());
  return 0;
}

int runCalibrateCamera(int argc, char** argv) {
  ArgParser p(
      "calibrate camera",
      "--board SPEC (--images DIR | --virtual | --camera DEV) -o FILE [options]",
      "Calibrates the camera's lens (focal lengths, principal point, distortion k1 k2 p1 p2 [k3])\n"
      "from views of a printed board. Each view is screened: not found, blurred, or a duplicate\n"
      "of an earlier one (the board not moved) is reported and left out. The result replaces the\n"
      "camera in the calibration file (--calib: the rest of it, the response included, is kept).\n"
      "Sources:\n"
      "  --images DIR   board images (PNG/JPEG/TIFF), or a session folder's VIEW/board.png\n"
      "  --virtual      the virtual rig: a known camera, the board at random poses\n"
      "  --camera DEV   live: a window shows the camera with the board's corners and the\n"
      "                 coverage so far; SPACE captures a view, Q or ESC ends (then fits)");
  addBoardOptions(p);
  p.option("images", "DIR", "read board images from DIR");
  p.option("output", "FILE", "calibration file to write");
  p.alias('o', "output");
  p.option("calib", "FILE", "calibration to start from (its projector, pose and response are kept)",
           "built-in virtual rig");
  addFitOptions(p);
  addVirtualOptions(p);
  addInteractiveOptions(p);
  if (const auto code = parseCommandLine(p, "calibrate camera", argc, argv, false)) return *code;
  const char* command = "calibrate camera";
  auto board = boardFrom(p);
  if (!board) return reportFailure(command, board.status());
  auto options = fitOptionsFrom(p);
  if (!options) return reportFailure(command, options.status());
  if (!p.has("output")) return reportFailure(command, invalidArgument("missing -o FILE"));
  if (int(p.has("images")) + int(p.has("virtual")) + int(p.has("camera")) != 1)
    return reportFailure(
        command, invalidArgument("give one source: --images DIR, --virtual or --camera DEV"));
  if (p.has("interactive") && !p.has("virtual"))
    return reportFailure(
        command,
        invalidArgument("--interactive goes with --virtual (--camera is always interactive)"));
  auto base = calibrationFrom(p);
  if (!base) return reportFailure(command, base.status());

  ScratchDir scratch;
  std::filesystem::path images_dir;
  std::optional<decode::RigCalibration> truth;
  if (p.has("images")) {
    images_dir = *p.get("images");
  } else if (p.has("virtual") && !p.has("interactive")) {
    auto vo = virtualOptionsFrom(p, *board, true);
    if (!vo) return reportFailure(command, vo.status());
    images_dir =
        p.has("save-session") ? std::filesystem::path(*p.get("save-session")) : scratch.path();
    auto session = calibrate::renderVirtualSession(*vo, images_dir);
    if (!session) return reportFailure(command, session.status());
    truth = vo->truth;
    std::printf("calibrate camera: rendered %d views of %s with the virtual rig into %s\n",
                vo->views, board->toString().c_str(), images_dir.string().c_str());
  } else {
    images_dir =
        p.has("save-session") ? std::filesystem::path(*p.get("save-session")) : scratch.path();
    const Status captured = captureCameraViews(p, *board, options->screen, images_dir);
    if (!captured.isOk()) return reportFailure(command, captured);
  }
  auto images = calibrate::loadBoardImages(images_dir);
  if (!images) return reportFailure(command, images.status());
  auto report = calibrate::calibrateCamera(*board, *images, *options);
  if (!report) return reportFailure(command, report.status());
  printReport("camera", *report);
  if (truth) {
    const auto& t = truth->camera;
    const auto& c = report->rig.camera;
    std::printf(
        "calibrate camera: the virtual camera's truth: fx %.2f fy %.2f cx %.2f cy %.2f k1 %.5f k2 "
        "%.5f; "
        "recovered fx %+.2f fy %+.2f cx %+.2f cy %+.2f off\n",
        t.fx, t.fy, t.cx, t.cy, t.distortion[0], t.distortion[1], c.fx - t.fx, c.fy - t.fy,
        c.cx - t.cx, c.cy - t.cy);
  }
  decode::RigCalibration out = *base;
  out.camera = report->rig.camera;
  if (!p.has("calib")) {
    std::printf(
        "calibrate camera: no --calib given: the projector and pose in %s are the built-in "
        "placeholders; "
        "calibrate them with fringe calibrate projector --calib %s\n",
        p.get("output")->c_str(), p.get("output")->c_str());
  }
  if (Status s = io::writeCalibration(*p.get("output"), out); !s.isOk())
    return reportFailure(command, s);
  if (Status s = writeReport(p, *report); !s.isOk()) return reportFailure(command, s);
  std::printf("calibrate camera: wrote %s\n", p.get("output")->c_str());
  return 0;
}

// projector (camera from --calib) and system (camera too) share everything but that.
int runProjectorOrSystem(int argc, char** argv, bool system) {
  const std::string command = system ? "calibrate system" : "calibrate projector";
  ArgParser p(
      command,
      system ? "(--session DIR [--camera-images DIR] | --virtual | --camera DEV) -o FILE [options]"
             : "--calib FILE (--session DIR | --virtual | --camera DEV) -o FILE [options]",
      system
          ? "Calibrates the whole rig: the camera's lens from --camera-images (held fixed after),\n"
            "or from the session's board.png views (then lenses and pose are refined together at\n"
            "the end), the projector's lens and the projector's pose. The projector's points come\n"
            "from --method (see fringe calibrate projector). With --virtual both sets of views "
            "are\n"
            "rendered: camera-only views under room light, and projector views."
          : "Calibrates the projector's lens and its pose relative to the camera, the camera's "
            "lens\n"
            "taken from --calib. Methods:\n"
            "  homography       (default) Moreno & Taubin: Gray-code + phase sets along columns "
            "and\n"
            "                   rows decode each camera pixel's projector pixel; a local "
            "homography\n"
            "                   round each printed corner maps it into the projector, sub-pixel\n"
            "  inverse-camera   the seed's method: the printed corners give the board's plane; a\n"
            "                   projected checkerboard on the board's blank strip is found by the\n"
            "                   camera and its corners put on that plane");
  addBoardOptions(p);
  p.option("session", "DIR", "a session folder (session.json and VIEW/ folders; see the README)");
  if (system)
    p.option("camera-images", "DIR",
             "board images for the camera's lens (else the session's views)");
  p.option("method", "NAME", "homography or inverse-camera", "homography");
  p.option("output", "FILE", "calibration file to write");
  p.alias('o', "output");
  p.option("calib", "FILE",
           system ? "calibration whose response (gamma) corrects the decoded phase and is kept in "
                    "the output"
                  : "the calibration with the camera's lens (fringe calibrate camera); its "
                    "response is used and kept");
  p.option("window", "PX", "homography: half-width of the window round each corner", "24");
  addFitOptions(p);
  addVirtualOptions(p);
  addInteractiveOptions(p);
  if (const auto code = parseCommandLine(p, command, argc, argv, false)) return *code;
  auto options = fitOptionsFrom(p);
  if (!options) return reportFailure(command, options.status());
  auto window = p.getInt("window", 24, 3, 200);
  if (!window) return reportFailure(command, window.status());
  options->homography.half_window = *window;
  if (!p.has("output")) return reportFailure(command, invalidArgument("missing -o FILE"));
  if (int(p.has("session")) + int(p.has("virtual")) + int(p.has("camera")) != 1)
    return reportFailure(
        command, invalidArgument("give one source: --session DIR, --virtual or --camera DEV"));
  if (p.has("interactive") && !p.has("virtual"))
    return reportFailure(
        command,
        invalidArgument("--interactive goes with --virtual (--camera is always interactive)"));
  if (!system && !p.has("calib"))
    return reportFailure(
        command, invalidArgument("missing --calib FILE with the camera's lens (fringe calibrate "
                                 "camera writes it; fringe calibrate system does both)"));
  std::optional<decode::RigCalibration> base;
  if (p.has("calib")) {
    auto read = io::readCalibration(*p.get("calib"));
    if (!read) return reportFailure(command, read.status());
    base = std::move(read.value());
    options->response = base->response;
  }

  ScratchDir scratch;
  std::filesystem::path session_dir;
  std::optional<decode::RigCalibration> truth;
  std::optional<calibrate::SessionSpec> spec;
  std::optional<decode::LensModel> camera;
  if (base && !system) camera = base->camera;
  if (p.has("session")) {
    session_dir = *p.get("session");
  } else if (p.has("virtual") && !p.has("interactive")) {
    auto board = boardFrom(p);
    if (!board) return reportFailure(command, board.status());
    auto vo = virtualOptionsFrom(p, *board, false);
    if (!vo) return reportFailure(command, vo.status());
    if (options->method == calibrate::ProjectorMethod::kInverseCamera && board->blank_mm <= 0)
      return reportFailure(
          command, invalidArgument("the inverse-camera method needs a board with a blank strip "
                                   "(--board ...:blank=MM)"));
    session_dir =
        p.has("save-session") ? std::filesystem::path(*p.get("save-session")) : scratch.path();
    auto session = calibrate::renderVirtualSession(*vo, session_dir);
    if (!session) return reportFailure(command, session.status());
    truth = vo->truth;
    std::printf("%s: rendered %d views of %s with the virtual rig into %s\n", command.c_str(),
                vo->views, board->toString().c_str(), session_dir.string().c_str());
    if (system && !p.has("camera-images")) {
      // The camera's own views first, the board anywhere in the image (room light).
      auto co = virtualOptionsFrom(p, *board, true);
      if (!co) return reportFailure(command, co.status());
      co->seed += 1000;
      const auto camera_dir = session_dir / "camera";
      auto rendered = calibrate::renderVirtualSession(*co, camera_dir);
      if (!rendered) return reportFailure(command, rendered.status());
      (void)p.set("camera-images", camera_dir.string());  // an unbound option: cannot fail
      std::printf("%s: and %d camera-only views into %s\n", command.c_str(), co->views,
                  camera_dir.string().c_str());
    }
  } else {
    auto board = boardFrom(p);
    if (!board) return reportFailure(command, board.status());
    session_dir =
        p.has("save-session") ? std::filesystem::path(*p.get("save-session")) : scratch.path();
    const Status captured = captureProjectorSession(p, *board, options->method, session_dir);
    if (!captured.isOk()) return reportFailure(command, captured);
  }
  auto read_spec = calibrate::readSessionSpec(session_dir);
  if (!read_spec) return reportFailure(command, read_spec.status());
  spec = std::move(read_spec.value());
  if (p.has("board")) {
    auto board = boardFrom(p);
    if (!board) return reportFailure(command, board.status());
    if (board->toString() != spec->board.toString())
      std::printf("%s: note: --board %s differs from the session's %s; using --board\n",
                  command.c_str(), board->toString().c_str(), spec->board.toString().c_str());
    spec->board = *board;
  }
  CalibrationReport camera_report;
  bool camera_fitted = false;
  if (system && p.has("camera-images")) {
    auto images = calibrate::loadBoardImages(*p.get("camera-images"));
    if (!images) return reportFailure(command, images.status());
    auto fitted = calibrate::calibrateCamera(spec->board, *images, *options);
    if (!fitted) return reportFailure(command, fitted.status());
    camera_report = std::move(fitted.value());
    camera = camera_report.rig.camera;
    camera_fitted = true;
    printReport("system", camera_report);
  }
  auto report =
      calibrate::calibrateSession(session_dir, *spec, camera ? &*camera : nullptr, *options);
  if (!report) return reportFailure(command, report.status());
  printReport(system ? "system" : "projector", *report);
  if (camera_fitted) {  // printed above with its own views; the JSON report holds it too
    report->has_camera = true;
    report->camera = camera_report.camera;
    report->warnings.insert(report->warnings.begin(), camera_report.warnings.begin(),
                            camera_report.warnings.end());
  }
  decode::RigCalibration out = report->rig;
  if (base) out.response = base->response;
  if (truth) {
    const auto& t = truth->projector;
    const auto& c = out.projector;
    const Eigen::Vector3d centre = out.projectorCentre(), true_centre = truth->projectorCentre();
    const double angle =
        Eigen::AngleAxisd(out.R * truth->R.transpose()).angle() * 180.0 / 3.14159265358979323846;
    std::printf(
        "%s: the virtual projector's truth: fx %.2f fy %.2f cx %.2f cy %.2f; recovered fx %+.2f fy "
        "%+.2f "
        "cx %+.2f cy %+.2f off; projector centre %.2f mm off, rotation %.3f degrees off\n",
        command.c_str(), t.fx, t.fy, t.cx, t.cy, c.fx - t.fx, c.fy - t.fy, c.cx - t.cx, c.cy - t.cy,
        (centre - true_centre).norm(), angle);
  }
  if (auto problems = out.check(); !problems.empty())
    return reportFailure(command,
                         badInput("the fitted calibration is not usable: " + joinProblems(problems)));
  if (Status s = io::writeCalibration(*p.get("output"), out); !s.isOk())
    return reportFailure(command, s);
  if (Status s = writeReport(p, *report); !s.isOk()) return reportFailure(command, s);
  std::printf("%s: wrote %s%s\n", command.c_str(), p.get("output")->c_str(),
              base && !base->response.isLinear() ? " (with the response of --calib)" : "");
  return 0;
}

int runCalibrateProjector(int argc, char** argv) {
  return runProjectorOrSystem(argc, argv, false);
}
int runCalibrateSystem(int argc, char** argv) {
  return runProjectorOrSystem(argc, argv, true);
}

int runCalibrateCheck(int argc, char** argv) {
  ArgParser p(
      "calibrate check", "--calib FILE (--view DIR | --virtual) [options]",
      "Scans the flat board with the calibration and reports what it measures: the decoded\n"
      "surface's flatness about a fitted plane, and the scale error of the printed corners put\n"
      "on that surface (their spacing against the square size). A good calibration gives a\n"
      "flatness near the depth noise and a scale error under 0.1%. --view DIR holds board.png\n"
      "and the column Gray-code + phase set (a session view, or fringe calibrate patterns).");
  p.option("calib", "FILE", "the calibration to check");
  addBoardOptions(p);
  p.option("view", "DIR", "a view folder: board.png and col-*.png");
  p.option("session", "DIR", "the session the view belongs to (its session.json gives the period)");
  p.flag("virtual",
         "render the board in front of the virtual rig (whose truth the calibration should match)");
  p.option("distance", "MM", "virtual: the board's distance", "800");
  p.option("tilt", "DEG", "virtual: the board's tilt about the vertical axis", "20");
  p.option("max-flatness-mm", "MM", "exit 3 when the flatness rms is worse", "");
  p.option("max-scale-error", "PERCENT", "exit 3 when the scale error is worse", "");
  if (const auto code = parseCommandLine(p, "calibrate check", argc, argv, false)) return *code;
  const char* command = "calibrate check";
  if (!p.has("calib")) return reportFailure(command, invalidArgument("missing --calib FILE"));
  auto rig = io::readCalibration(*p.get("calib"));
  if (!rig) return reportFailure(command, rig.status());
  auto board = boardFrom(p);
  if (!board) return reportFailure(command, board.status());
  if (int(p.has("view")) + int(p.has("virtual")) != 1)
    return reportFailure(command, invalidArgument("give one source: --view DIR or --virtual"));
  calibrate::SessionSpec spec;
  spec.board = *board;
  spec.projector_width = rig->projector.width;
  spec.projector_height = rig->projector.height;
  ScratchDir scratch;
  std::filesystem::path view_dir;
  if (p.has("view")) {
    view_dir = *p.get("view");
    const std::filesystem::path session =
        p.has("session") ? std::filesystem::path(*p.get("session")) : view_dir.parent_path();
    if (std::filesystem::exists(session / "session.json")) {
      auto read = calibrate::readSessionSpec(session);
      if (!read) return reportFailure(command, read.status());
      spec.period = read->period;
    }
  } else {
    auto distance = p.getDouble("distance", 800, 200, 5000);
    auto tilt = p.getDouble("tilt", 20, -60, 60);
    if (!distance) return reportFailure(command, distance.status());
    if (!tilt) return reportFailure(command, tilt.status());
    auto vo = virtualOptionsFrom(p, *board, false);
    if (!vo) return reportFailure(command, vo.status());
    vo->views = 1;
    vo->projected_checker = false;
    vo->distance_min = vo->distance_max = *distance;
    vo->max_tilt_degrees = 0;
    vo->parallel_views = true;
    // A fixed, tilted pose: turned about the vertical axis, centred on the camera's axis.
    const auto& b = vo->board;
    calibrate::BoardPose pose;
    pose.R = Eigen::AngleAxisd(*tilt * 3.14159265358979323846 / 180.0, Eigen::Vector3d::UnitY())
                 .toRotationMatrix();
    pose.t = Eigen::Vector3d(0, 0, *distance) -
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
  if (p.has("max-flatness-mm")) {
    auto limit = p.getDouble("max-flatness-mm", 1, 0, 1000);
    if (!limit) return reportFailure(command, limit.status());
    if (check->flatness_rms_mm > *limit) {
      std::printf("calibrate check: FAILED: flatness %.3f mm rms is over %.3f mm\n",
                  check->flatness_rms_mm, *limit);
      code = 3;
    }
  }
  if (p.has("max-scale-error")) {
    auto limit = p.getDouble("max-scale-error", 1, 0, 100);
    if (!limit) return reportFailure(command, limit.status());
    if (std::fabs(check->scale_error_percent) > *limit) {
      std::printf("calibrate check: FAILED: scale error %+.3f%% is over %.3f%%\n",
                  check->scale_error_percent, *limit);
      code = 3;
    }
  }
  return code;
}

}  // namespace fringe::tools
