// `fringe calibrate board|camera|projector|system`: the rig's geometry from board views
// (calibrate/). Offline from folders, rendered by the virtual rig (--virtual), or
// captured live (--camera, calibrate_interactive.cpp). Every run prints the per-view errors,
// the coverage maps and warnings that say what to do, and can write them as JSON (--report).
#include "calibrate_geometry.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <random>
#include <sstream>
#include <type_traits>

#include "args.h"
#include "commands.h"
#include "fringe/calibrate/board.h"
#include "fringe/calibrate/plane_check.h"
#include "fringe/calibrate/session.h"
#include "fringe/calibrate/virtual_session.h"
#include "fringe/io/atomic_file.h"
#include "fringe/io/calibration_file.h"
#include "fringe/io/writers.h"
#include "option_checks.h"

namespace fringe::tools {
namespace {

using calibrate::BoardSpec;
using calibrate::CalibrationOptions;
using calibrate::CalibrationReport;

constexpr const char* kVirtualBoard = "checker:9x7:25:blank=200";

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

// What every fit is told (--report, --exclude, --fit-k3, --max-blur, --min-views; the
// projector's --method and --window too), bound to `calibration` with its ranges in
// CalibrationOptions::check(). --fit-k3 and --min-views are bound to the camera's fit and
// hold for both: resolved() copies them to the projector's.
struct FitOptions {
  CalibrationOptions calibration;
  std::string report;  // also write the report as JSON here; "": not

  CalibrationOptions resolved() const {
    CalibrationOptions o = calibration;
    o.projector_fit.fit_k3 = o.camera_fit.fit_k3;
    o.projector_fit.min_views = o.camera_fit.min_views;
    return o;
  }
};

Status writeReport(const FitOptions& fit, const CalibrationReport& report) {
  if (fit.report.empty()) return Status::ok();
  return io::writeFileAtomically(fit.report, report.json());
}

// --views, --seed, --virtual-gamma and --noise: the options the rendered session is made from.
void bindVirtualSessionOptions(ArgParser& p, VirtualRigOptions& o) {
  p.bindWith("views", "N", "virtual: board poses to render", "24 camera, 12 projector",
             [&o](const std::string& text) { return parseInto("views", text, o.views); });
  p.bind("seed", o.seed, "N", "virtual: pose and noise seed");
  p.bind("virtual-gamma", o.gamma, "G", "virtual: the projector's gamma (1 = linear)");
  p.bind("noise", o.noise, "SIGMA", "virtual: camera read noise, 8-bit grey levels");
}

std::filesystem::path sessionFolder(const VirtualRigOptions& o, const ScratchDir& scratch) {
  return o.save_session.empty() ? scratch.path() : std::filesystem::path(o.save_session);
}

}  // namespace

Result<calibrate::VirtualSessionOptions> virtualSessionFrom(const VirtualRigOptions& v,
                                                            const BoardSpec& board,
                                                            bool camera_only) {
  if (const auto problems = v.check(); !problems.empty())
    return invalidArgument(joinProblems(problems));
  calibrate::VirtualSessionOptions o;
  o.truth = calibrate::calibrationTestRig();
  o.board = board;
  o.camera_only = camera_only;
  o.views = v.views.value_or(camera_only ? 24 : 12);
  o.max_tilt_degrees = camera_only ? 45 : 35;
  o.room_light = 1.6;
  o.photometric.exposure = 0.42;
  o.photometric.camera_blur_pixels = 0.6;  // optics; also what keeps projected edges from aliasing
  o.checker.squares_x = 8;
  o.checker.squares_y = 6;
  o.checker.square_px = 40;
  o.seed = uint32_t(v.seed);
  o.photometric.projector_response.gamma = v.gamma;
  o.photometric.read_noise = v.noise;
  o.projected_checker = board.blank_mm > 0;
  return o;
}

namespace {

// `fringe calibrate board`'s sheet.
struct SheetOptions {
  std::string output;
  double dpi = 300;
  double margin_mm = 15;  // white border round the pattern

  std::vector<std::string> check() const {
    std::vector<std::string> problems;
    if (!(dpi >= 50 && dpi <= 2400))
      problems.push_back("the printer resolution must be 50..2400 dpi");
    if (!(margin_mm >= 0 && margin_mm <= 200)) problems.push_back("the margin must be 0..200 mm");
    return problems;
  }
};

// What `fringe calibrate camera|projector|system` are told; --board, --calib and the live
// capture's options (calibrate_interactive.cpp) are read from the parser.
struct GeometryOptions {
  std::string output;
  std::string images;         // camera: board images
  std::string session;        // projector, system: a session folder
  std::string camera_images;  // system: board images for the camera's lens
  FitOptions fit;
  VirtualRigOptions virtual_rig;

  // The virtual rig's options count only with --virtual.
  std::vector<std::string> check() const {
    std::vector<std::string> problems = fit.resolved().check();
    if (virtual_rig.enabled)
      for (auto& p : virtual_rig.check()) problems.push_back(p);
    return problems;
  }
};


void addFitOptions(ArgParser& p, FitOptions& o) {
  CalibrationOptions& c = o.calibration;
  p.bind("report", o.report, "FILE",
         "also write the report (per-view errors, coverage, warnings) as JSON");
  p.bindWith("exclude", "VIEW,...", "leave these views out (names as the report gives them)", "",
             [&c](const std::string& text) {
               c.exclude = splitList(text);
               return Status::ok();
             });
  p.bindFlag(
      "fit-k3", c.camera_fit.fit_k3,
      "fit the sixth-order radial term k3 too (wide-angle lenses with views reaching the corners)");
  p.bind("max-blur", c.screen.max_blur_px, "PX",
         "reject views whose board edges are blurred wider than this (Gaussian sigma)");
  p.bind("min-views", c.camera_fit.min_views, "N", "refuse to fit a lens with fewer views");
}

void addVirtualOptions(ArgParser& p, VirtualRigOptions& o) {
  p.bindFlag("virtual", o.enabled,
             "render the views with the virtual rig (a known camera and projector) instead of "
             "reading them");
  bindVirtualSessionOptions(p, o);
  p.bind("save-session", o.save_session, "DIR",
         "virtual: keep the rendered views in DIR (otherwise a temporary folder)");
}

}  // namespace

void addBoardOptions(ArgParser& p) {
  p.option("board", "SPEC",
           "the printed board: checker:CxR:SQUARE_MM or charuco:CxR:SQUARE_MM:MARKER_MM[:DICT], C "
           "x R squares, "
           "optionally :blank=MM (the white strip the inverse-camera method projects onto)",
           std::string(kVirtualBoard) + " with --virtual");
}

Result<BoardSpec> boardFrom(const ArgParser& p) {
  if (!p.has("board")) {
    if (p.has("virtual")) return calibrate::parseBoardSpec(kVirtualBoard);
    return invalidArgument("missing --board SPEC (the printed board, e.g. checker:9x7:25)");
  }
  return calibrate::parseBoardSpec(*p.get("board"));
}

int runCalibrateBoard(int argc, char** argv) {
  ArgParser p(
      "calibrate board", "--board SPEC -o FILE.png [--dpi N]",
      "Writes the board to print: the pattern, the blank strip if the spec has one, and a white\n"
      "border. Print it at 100% scale on a flat, rigid backing, then measure a square with a\n"
      "ruler and give that size in --board: the calibration's scale is the square size.");
  SheetOptions o;
  addBoardOptions(p);
  p.bind("output", o.output, "FILE", "PNG to write");
  p.alias('o', "output");
  p.bind("dpi", o.dpi, "N", "printer resolution");
  p.bind("margin-mm", o.margin_mm, "MM", "white border round the pattern");
  if (const auto code = parseCommandLine(p, "calibrate board", argc, argv, false)) return *code;
  const char* command = "calibrate board";
  auto board = boardFrom(p);
  if (!board) return reportFailure(command, board.status());
  if (const auto problems = o.check(); !problems.empty())
    return reportFailure(command, invalidArgument(joinProblems(problems)));
  if (o.output.empty()) return reportFailure(command, invalidArgument("missing -o FILE.png"));
  const double dpi = o.dpi, margin = o.margin_mm;
  // Whole pixels per square, so the printed squares are all alike; margins and strip rounded.
  const double square_px = std::max(1.0, std::round(board->square_mm * dpi / 25.4));
  const double mm_per_pixel = board->square_mm / square_px;
  BoardSpec rounded = *board;
  rounded.blank_mm = std::round(board->blank_mm / mm_per_pixel) * mm_per_pixel;
  auto sheet =
      calibrate::drawSheet(rounded, mm_per_pixel, std::round(margin / mm_per_pixel) * mm_per_pixel);
  if (!sheet) return reportFailure(command, sheet.status());
  const Status written = io::writePng8(o.output, sheet->pixels.cview(), sheet->pixels.width(), 1);
  if (!written.isOk()) return reportFailure(command, written);
  std::printf(
      "calibrate board: wrote %s: %dx%d pixels, %.1f x %.1f mm at %.2f dpi (%g mm squares of %.0f "
      "px)\n",
      o.output.c_str(), sheet->pixels.width(), sheet->pixels.height(),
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
  GeometryOptions o;
  addBoardOptions(p);
  p.bind("images", o.images, "DIR", "read board images from DIR");
  p.bind("output", o.output, "FILE", "calibration file to write");
  p.alias('o', "output");
  p.option("calib", "FILE", "calibration to start from (its projector, pose and response are kept)",
           "built-in virtual rig");
  addFitOptions(p, o.fit);
  addVirtualOptions(p, o.virtual_rig);
  LiveCaptureOptions live;
  addInteractiveOptions(p, live);
  if (const auto code = parseCommandLine(p, "calibrate camera", argc, argv, false)) return *code;
  const char* command = "calibrate camera";
  auto board = boardFrom(p);
  if (!board) return reportFailure(command, board.status());
  if (const auto problems = o.check(); !problems.empty())
    return reportFailure(command, invalidArgument(joinProblems(problems)));
  const CalibrationOptions options = o.fit.resolved();
  if (o.output.empty()) return reportFailure(command, invalidArgument("missing -o FILE"));
  if (int(!o.images.empty()) + int(o.virtual_rig.enabled) + int(p.has("camera")) != 1)
    return reportFailure(
        command, invalidArgument("give one source: --images DIR, --virtual or --camera DEV"));
  if (p.has("interactive") && !o.virtual_rig.enabled)
    return reportFailure(
        command,
        invalidArgument("--interactive goes with --virtual (--camera is always interactive)"));
  auto base = calibrationFrom(p);
  if (!base) return reportFailure(command, base.status());

  ScratchDir scratch;
  std::filesystem::path images_dir;
  std::optional<decode::RigCalibration> truth;
  if (!o.images.empty()) {
    images_dir = o.images;
  } else if (o.virtual_rig.enabled && !p.has("interactive")) {
    auto vo = virtualSessionFrom(o.virtual_rig, *board, true);
    if (!vo) return reportFailure(command, vo.status());
    images_dir = sessionFolder(o.virtual_rig, scratch);
    auto session = calibrate::renderVirtualSession(*vo, images_dir);
    if (!session) return reportFailure(command, session.status());
    truth = vo->truth;
    std::printf("calibrate camera: rendered %d views of %s with the virtual rig into %s\n",
                vo->views, board->toString().c_str(), images_dir.string().c_str());
  } else {
    images_dir = sessionFolder(o.virtual_rig, scratch);
    const Status captured =
        captureCameraViews(p, live, o.virtual_rig, *board, options.screen, images_dir);
    if (!captured.isOk()) return reportFailure(command, captured);
  }
  auto images = calibrate::loadBoardImages(images_dir);
  if (!images) return reportFailure(command, images.status());
  auto report = calibrate::calibrateCamera(*board, *images, options);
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
        o.output.c_str(), o.output.c_str());
  }
  if (Status s = io::writeCalibration(o.output, out); !s.isOk()) return reportFailure(command, s);
  if (Status s = writeReport(o.fit, *report); !s.isOk()) return reportFailure(command, s);
  std::printf("calibrate camera: wrote %s\n", o.output.c_str());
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
  GeometryOptions o;
  CalibrationOptions& fit = o.fit.calibration;
  addBoardOptions(p);
  p.bind("session", o.session, "DIR",
         "a session folder (session.json and VIEW/ folders; see the README)");
  if (system)
    p.bind("camera-images", o.camera_images, "DIR",
           "board images for the camera's lens (else the session's views)");
  p.bindChoice<calibrate::ProjectorMethod>(
      "method", fit.method,
      {{"homography", calibrate::ProjectorMethod::kHomography},
       {"inverse-camera", calibrate::ProjectorMethod::kInverseCamera}},
      "how the projector's points are found: local homographies (Moreno & Taubin) or the\n"
      "inverse camera (the seed's method); see fringe calibrate projector --help");
  p.bind("output", o.output, "FILE", "calibration file to write");
  p.alias('o', "output");
  p.option("calib", "FILE",
           system ? "calibration whose response (gamma) corrects the decoded phase and is kept in "
                    "the output"
                  : "the calibration with the camera's lens (fringe calibrate camera); its "
                    "response is used and kept");
  p.bind("window", fit.homography.half_window, "PX",
         "homography: half-width of the window round each corner");
  addFitOptions(p, o.fit);
  addVirtualOptions(p, o.virtual_rig);
  LiveCaptureOptions live;
  addInteractiveOptions(p, live);
  if (const auto code = parseCommandLine(p, command, argc, argv, false)) return *code;
  if (const auto problems = o.check(); !problems.empty())
    return reportFailure(command, invalidArgument(joinProblems(problems)));
  CalibrationOptions options = o.fit.resolved();
  if (o.output.empty()) return reportFailure(command, invalidArgument("missing -o FILE"));
  if (int(!o.session.empty()) + int(o.virtual_rig.enabled) + int(p.has("camera")) != 1)
    return reportFailure(
        command, invalidArgument("give one source: --session DIR, --virtual or --camera DEV"));
  if (p.has("interactive") && !o.virtual_rig.enabled)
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
    options.response = base->response;
  }

  ScratchDir scratch;
  std::filesystem::path session_dir;
  std::optional<decode::RigCalibration> truth;
  std::optional<calibrate::SessionSpec> spec;
  std::optional<decode::LensModel> camera;
  if (base && !system) camera = base->camera;
  if (!o.session.empty()) {
    session_dir = o.session;
  } else if (o.virtual_rig.enabled && !p.has("interactive")) {
    auto board = boardFrom(p);
    if (!board) return reportFailure(command, board.status());
    auto vo = virtualSessionFrom(o.virtual_rig, *board, false);
    if (!vo) return reportFailure(command, vo.status());
    if (options.method == calibrate::ProjectorMethod::kInverseCamera && board->blank_mm <= 0)
      return reportFailure(
          command, invalidArgument("the inverse-camera method needs a board with a blank strip "
                                   "(--board ...:blank=MM)"));
    session_dir = sessionFolder(o.virtual_rig, scratch);
    auto session = calibrate::renderVirtualSession(*vo, session_dir);
    if (!session) return reportFailure(command, session.status());
    truth = vo->truth;
    std::printf("%s: rendered %d views of %s with the virtual rig into %s\n", command.c_str(),
                vo->views, board->toString().c_str(), session_dir.string().c_str());
    if (system && o.camera_images.empty()) {
      // The camera's own views first, the board anywhere in the image (room light).
      auto co = virtualSessionFrom(o.virtual_rig, *board, true);
      if (!co) return reportFailure(command, co.status());
      co->seed += 1000;
      const auto camera_dir = session_dir / "camera";
      auto rendered = calibrate::renderVirtualSession(*co, camera_dir);
      if (!rendered) return reportFailure(command, rendered.status());
      o.camera_images = camera_dir.string();
      std::printf("%s: and %d camera-only views into %s\n", command.c_str(), co->views,
                  camera_dir.string().c_str());
    }
  } else {
    auto board = boardFrom(p);
    if (!board) return reportFailure(command, board.status());
    session_dir = sessionFolder(o.virtual_rig, scratch);
    const Status captured =
        captureProjectorSession(p, live, o.virtual_rig, *board, options.method, session_dir);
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
  if (system && !o.camera_images.empty()) {
    auto images = calibrate::loadBoardImages(o.camera_images);
    if (!images) return reportFailure(command, images.status());
    auto fitted = calibrate::calibrateCamera(spec->board, *images, options);
    if (!fitted) return reportFailure(command, fitted.status());
    camera_report = std::move(fitted.value());
    camera = camera_report.rig.camera;
    camera_fitted = true;
    printReport("system", camera_report);
  }
  auto report =
      calibrate::calibrateSession(session_dir, *spec, camera ? &*camera : nullptr, options);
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
  if (Status s = io::writeCalibration(o.output, out); !s.isOk()) return reportFailure(command, s);
  if (Status s = writeReport(o.fit, *report); !s.isOk()) return reportFailure(command, s);
  std::printf("%s: wrote %s%s\n", command.c_str(), o.output.c_str(),
              base && !base->response.isLinear() ? " (with the response of --calib)" : "");
  return 0;
}

int runCalibrateProjector(int argc, char** argv) {
  return runProjectorOrSystem(argc, argv, false);
}
int runCalibrateSystem(int argc, char** argv) {
  return runProjectorOrSystem(argc, argv, true);
}

}  // namespace fringe::tools
