// Rendered calibration sessions; see virtual_session.h.
#include "fringe/calibrate/virtual_session.h"

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "fringe/decode/pattern_set.h"
#include "fringe/io/atomic_file.h"
#include "fringe/io/writers.h"

namespace fringe::calibrate {
namespace {

constexpr double kRadians = 3.14159265358979323846 / 180.0;
constexpr double kSheetMarginMm = 25.0;  // white border round the pattern: the detectors need it
constexpr uint8_t kPrintedBlack = 20;    // toner reflects a little

Eigen::Matrix3d eulerDegrees(double rx, double ry, double rz) {
  return (Eigen::AngleAxisd(rz * kRadians, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(ry * kRadians, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rx * kRadians, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

bool inside(const Eigen::Vector2d& p, int width, int height, double margin) {
  return p.x() >= margin && p.y() >= margin && p.x() <= width - 1 - margin &&
         p.y() <= height - 1 - margin;
}

// A point on the board (camera frame) seen by the camera and lit by the projector, both from
// the front.
bool visibleAndLit(const decode::RigCalibration& rig, const Eigen::Vector3d& X,
                   const Eigen::Vector3d& normal, double margin) {
  if (X.z() <= 0 || normal.dot(-X.normalized()) < 0.25) return false;
  if (!inside(rig.camera.project(X), rig.camera.width, rig.camera.height, margin)) return false;
  const Eigen::Vector3d P = rig.R * X + rig.T;
  if (P.z() <= 0 || normal.dot((rig.projectorCentre() - X).normalized()) < 0.25) return false;
  return inside(rig.projector.project(P), rig.projector.width, rig.projector.height, margin);
}

Status writeGrey(const std::filesystem::path& path, const Image<uint8_t>& image) {
  return io::writePng8(path.string(), image.cview(), image.width(), 1);
}

}  // namespace

std::vector<std::string> VirtualSessionOptions::check() const {
  std::vector<std::string> problems = board.check();
  for (auto& p : truth.check()) problems.push_back(p);
  for (auto& p : photometric.check()) problems.push_back(p);
  if (photometric.bit_depth != 8) problems.push_back("calibration sessions are rendered at 8 bits");
  if (views < 1 || views > 500) problems.push_back("views must be 1-500");
  if (!(distance_min > 50 && distance_max >= distance_min))
    problems.push_back("distances must be ordered and over 50 mm");
  if (!(max_tilt_degrees >= 0 && max_tilt_degrees <= 70))
    problems.push_back("tilt must be 0-70 degrees");
  if (projected_checker && !camera_only && board.blank_mm < checker.widthPx() * 0.1)
    problems.push_back(
        "the projected checker needs a blank strip on the board (--board ...:blank=MM)");
  return problems;
}

decode::RigCalibration calibrationTestRig() {
  decode::RigCalibration rig;
  rig.camera.width = 960;
  rig.camera.height = 768;
  rig.camera.fx = 1152.0;
  rig.camera.fy = 1150.5;
  rig.camera.cx = 487.3;
  rig.camera.cy = 377.9;
  rig.camera.distortion = {-0.11, 0.09, 0.0006, -0.0004, 0.0};
  rig.projector.width = 1024;
  rig.projector.height = 768;
  rig.projector.fx = rig.projector.fy = 1480.0;
  rig.projector.cx = 515.0;
  rig.projector.cy = 690.0;  // throws upwards, as most projectors do
  rig.projector.distortion = {0.04, -0.03, 0.0, 0.0, 0.0};
  // 180 mm to the right, 30 mm up, toed in to meet the camera's axis near 800 mm, and pitched
  // down so the middle of its upward throw lands on the camera's axis.
  const Eigen::Vector3d centre(180.0, -30.0, 10.0);
  const double pitch =
      std::atan2(rig.projector.cy - 0.5 * (rig.projector.height - 1), rig.projector.fy);
  const Eigen::Matrix3d toward =
      (Eigen::AngleAxisd(std::atan2(180.0, 800.0), Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  rig.R = toward;
  rig.T = -rig.R * centre;
  return rig;
}

Result<capture::SceneObject> boardObject(const BoardSpec& board, const BoardPose& pose,
                                         double texel_mm) {
  auto sheet = drawSheet(board, texel_mm, kSheetMarginMm, kPrintedBlack);
  if (!sheet) return sheet.status();
  capture::SceneObject o;
  o.kind = capture::ShapeKind::kPlane;
  const double w = sheet->pixels.width() * texel_mm, h = sheet->pixels.height() * texel_mm;
  o.size = Eigen::Vector3d(w, h, 0.0);
  o.albedo = 0.85;
  // Board coordinate b sits at plane-local b + offset.
  const Eigen::Vector3d offset(sheet->pattern_origin_mm.x - 0.5 * w,
                               sheet->pattern_origin_mm.y - 0.5 * h, 0.0);
  o.position = pose.t - pose.R * offset;
  const Eigen::Vector3d euler = pose.R.eulerAngles(2, 1, 0);  // z, y, x: R = Rz Ry Rx
  o.rotation_degrees = Eigen::Vector3d(euler[2], euler[1], euler[0]) / kRadians;
  o.texture = std::make_shared<const Image<uint8_t>>(std::move(sheet->pixels));
  o.texel_mm = texel_mm;
  return o;
}

Result<BoardPose> randomBoardPose(const VirtualSessionOptions& options, uint64_t seed,
                                  int view_index, cv::Point2i* checker_origin) {
  std::mt19937_64 rng(seed * 1000003ULL + uint64_t(view_index));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto range = [&](double lo, double hi) { return lo + (hi - lo) * unit(rng); };
  const auto& rig = options.truth;
  const BoardSpec& board = options.board;
  const bool with_checker = options.projected_checker && !options.camera_only;
  const auto& checker = options.checker;
  const Eigen::Vector3d projector_centre = rig.projectorCentre();
  for (int attempt = 0; attempt < 20000; ++attempt) {
    double rx = range(-options.max_tilt_degrees, options.max_tilt_degrees);
    double ry = range(-options.max_tilt_degrees, options.max_tilt_degrees);
    // Half the projector views with the board upside down: its printed corners then reach the
    // projector's right side too (the blank strip, on the right, takes the checker otherwise).
    double rz = range(-20.0, 20.0) + (!options.camera_only && unit(rng) < 0.5 ? 180.0 : 0.0);
    if (options.parallel_views) rx = ry = rz = 0.0;
    if (options.one_axis) rx = rz = 0.0;
    BoardPose pose;
    pose.R = eulerDegrees(rx, ry, rz);
    const double depth = range(options.distance_min, options.distance_max);
    Eigen::Vector3d anchor_board, anchor;
    cv::Point2i origin(0, 0);
    if (with_checker) {
      const int margin = 20;
      const int span_x = rig.projector.width - checker.widthPx() - 2 * margin;
      const int span_y = rig.projector.height - checker.heightPx() - 2 * margin;
      if (span_x < 0 || span_y < 0)
        return invalidArgument("the projected checker is larger than the projector image");
      origin = {margin + int(unit(rng) * span_x), margin + int(unit(rng) * span_y)};
      const Eigen::Vector2d centre_px(origin.x + 0.5 * checker.widthPx() - 0.5,
                                      origin.y + 0.5 * checker.heightPx() - 0.5);
      const Eigen::Vector2d n = rig.projector.pixelToNormalised(centre_px);
      const Eigen::Vector3d d = rig.R.transpose() * Eigen::Vector3d(n.x(), n.y(), 1.0);
      const double s = (depth - projector_centre.z()) / d.z();
      anchor = projector_centre + s * d;
      anchor_board = Eigen::Vector3d(board.patternWidthMm() + 0.5 * board.blank_mm,
                                     0.5 * board.patternHeightMm(), 0);
    } else {
      const double spread = options.camera_only ? 0.4 : 0.35;
      const Eigen::Vector2d px(range(0.5 - spread, 0.5 + spread) * rig.camera.width,
                               range(0.5 - spread, 0.5 + spread) * rig.camera.height);
      const Eigen::Vector2d n = rig.camera.pixelToNormalised(px);
      anchor = depth * Eigen::Vector3d(n.x(), n.y(), 1.0);
      anchor_board =
          Eigen::Vector3d(0.5 * board.patternWidthMm(), 0.5 * board.patternHeightMm(), 0);
    }
    pose.t = anchor - pose.R * anchor_board;
    const Eigen::Vector3d normal = pose.R * Eigen::Vector3d(0, 0, -1);
    bool ok = true;
    // The detectors need the whole pattern, its outer squares and a little white round it.
    const double quiet = 6.0, pw = board.patternWidthMm(), ph = board.patternHeightMm();
    for (const auto& [bx, by] : {std::pair{-quiet, -quiet},
                                 {pw + quiet, -quiet},
                                 {-quiet, ph + quiet},
                                 {pw + quiet, ph + quiet}}) {
      const Eigen::Vector3d X = pose.R * Eigen::Vector3d(bx, by, 0.0) + pose.t;
      if (X.z() <= 0 || !inside(rig.camera.project(X), rig.camera.width, rig.camera.height, 4.0))
        ok = false;
    }
    for (const auto& c : board.corners()) {
      if (!ok) break;
      const Eigen::Vector3d X = pose.R * Eigen::Vector3d(c.x, c.y, c.z) + pose.t;
      const bool seen = options.camera_only ? X.z() > 0 && normal.dot(-X.normalized()) > 0.25 &&
                                                  inside(rig.camera.project(X), rig.camera.width,
                                                         rig.camera.height, 12.0)
                                            : visibleAndLit(rig, X, normal, 12.0);
      if (!seen) {
        ok = false;
        break;
      }
    }
    if (ok && with_checker) {
      ProjectedChecker placed = checker;
      placed.origin = origin;
      // Where a projector pixel's ray meets the board plane (board millimetres), and whether
      // it is in front of the projector.
      const auto onBoard = [&](double px, double py, Eigen::Vector3d& X, Eigen::Vector3d& b) {
        const Eigen::Vector2d n = rig.projector.pixelToNormalised(Eigen::Vector2d(px, py));
        const Eigen::Vector3d d = rig.R.transpose() * Eigen::Vector3d(n.x(), n.y(), 1.0);
        // Ray from the projector meets the board plane: normal . (X - t) = 0.
        const double s = normal.dot(pose.t - projector_centre) / normal.dot(d);
        X = projector_centre + s * d;
        b = pose.R.transpose() * (X - pose.t);
        return s > 0;
      };
      const double strip_left = board.patternWidthMm(),
                   strip_right = board.patternWidthMm() + board.blank_mm;
      // The whole projected checker, its outer squares included, on the blank strip with 2 mm
      // to spare (its image of a rectangle is convex, so its four outer corners decide): an
      // outer square over the print makes the detector see a different grid.
      const double left = origin.x - 0.5, top = origin.y - 0.5;
      const double right = left + placed.widthPx(), bottom = top + placed.heightPx();
      for (const auto& [px, py] :
           {std::pair{left, top}, {right, top}, {left, bottom}, {right, bottom}}) {
        Eigen::Vector3d X, b;
        if (!onBoard(px, py, X, b) || !(b.x() > strip_left + 2.0 && b.x() < strip_right - 2.0 &&
                                        b.y() > 2.0 && b.y() < ph - 2.0)) {
          ok = false;
          break;
        }
      }
      for (const auto& pc : placed.corners()) {
        if (!ok) break;
        Eigen::Vector3d X, b;
        if (!onBoard(pc.x, pc.y, X, b) ||
            !inside(rig.camera.project(X), rig.camera.width, rig.camera.height, 12.0))
          ok = false;
      }
    }
    if (!ok) continue;
    if (checker_origin != nullptr) *checker_origin = origin;
    return pose;
  }
  return badInput(
      "no board pose puts the whole board in both the camera's and the projector's view at " +
      std::to_string(int(options.distance_min)) + "-" + std::to_string(int(options.distance_max)) +
      " mm (a smaller board, or other distances)");
}

Result<std::unique_ptr<capture::VirtualRig>> boardRig(const VirtualSessionOptions& options,
                                                      const BoardPose& pose, int frame_seed) {
  auto object = boardObject(options.board, pose, options.texel_mm);
  if (!object) return object.status();
  capture::SceneSpec scene;
  scene.objects.push_back(std::move(object.value()));
  capture::PhotometricOptions photometric = options.photometric;
  photometric.seed = options.photometric.seed + uint32_t(frame_seed);
  if (options.camera_only) photometric.ambient = options.room_light;  // as renderVirtualSession
  return capture::VirtualRig::create(options.truth, scene, photometric);
}

Result<Image<uint8_t>> renderBoardView(const VirtualSessionOptions& options,
                                       capture::VirtualRig& rig, const Image<float>* pattern) {
  Image<float> white;
  if (pattern == nullptr) {
    white.reset(options.truth.projector.width, options.truth.projector.height);
    white.fill(options.camera_only ? 0.0f : 1.0f);  // camera-only views: the projector off
    pattern = &white;
  }
  Image<uint8_t> out(options.truth.camera.width, options.truth.camera.height);
  FRINGE_RETURN_IF_ERROR(rig.render(0, pattern->cview(), out.view()));
  return out;
}

Result<Image<uint8_t>> renderBoardView(const VirtualSessionOptions& options, const BoardPose& pose,
                                       const Image<float>* pattern, int frame_seed) {
  auto rig = boardRig(options, pose, frame_seed);
  if (!rig) return rig.status();
  return renderBoardView(options, **rig, pattern);
}

Result<VirtualSession> renderVirtualSession(const VirtualSessionOptions& options,
                                            const std::filesystem::path& dir) {
  if (auto problems = options.check(); !problems.empty()) return invalidArgument(joinProblems(problems));
  FRINGE_RETURN_IF_ERROR(io::prepareOutputDirectory(dir.string()));
  VirtualSession session;
  SessionSpec& spec = session.spec;
  spec.board = options.board;
  spec.projector_width = options.truth.projector.width;
  spec.projector_height = options.truth.projector.height;
  spec.period = options.period;
  spec.checker = options.checker;
  const int pw = spec.projector_width, ph = spec.projector_height;
  const bool structured_light = options.structured_light && !options.camera_only;
  const bool projected_checker = options.projected_checker && !options.camera_only;
  std::vector<Image<float>> columns, rows;
  if (structured_light) {
    auto c = decode::generatePatternSet(spec.columnSet());
    if (!c) return c.status();
    columns = std::move(c.value());
    auto r = decode::generatePatternSet(spec.rowSet());
    if (!r) return r.status();
    rows = std::move(r.value());
  }
  Image<float> white(pw, ph), black(pw, ph);
  white.fill(1.0f);
  black.fill(0.0f);
  for (int i = 0; i < options.views; ++i) {
    SessionView view;
    char name[32];
    std::snprintf(name, sizeof(name), "view-%02d", i + 1);
    view.name = name;
    auto pose = randomBoardPose(options, options.seed, i, &view.checker_origin);
    if (!pose) return pose.status();
    auto object = boardObject(options.board, *pose, options.texel_mm);
    if (!object) return object.status();
    capture::SceneSpec scene;
    scene.objects.push_back(std::move(object.value()));
    capture::PhotometricOptions photometric = options.photometric;
    photometric.seed = options.photometric.seed + uint32_t(i) * 7919u;
    if (options.camera_only) photometric.ambient = options.room_light;
    auto rig = capture::VirtualRig::create(options.truth, scene, photometric);
    if (!rig) return rig.status();
    const auto view_dir = dir / view.name;
    FRINGE_RETURN_IF_ERROR(io::prepareOutputDirectory(view_dir.string()));
    Image<uint8_t> frame(options.truth.camera.width, options.truth.camera.height);
    auto shoot = [&](const Image<float>& pattern, const std::string& file) -> Status {
      FRINGE_RETURN_IF_ERROR((*rig)->render(0, pattern.cview(), frame.view()));
      return writeGrey(view_dir / file, frame);
    };
    FRINGE_RETURN_IF_ERROR(shoot(options.camera_only ? black : white, "board.png"));
    if (projected_checker) {
      ProjectedChecker placed = options.checker;
      placed.origin = view.checker_origin;
      FRINGE_RETURN_IF_ERROR(shoot(black, "black.png"));
      FRINGE_RETURN_IF_ERROR(shoot(drawProjectedChecker(placed, pw, ph), "checker.png"));
    }
    if (structured_light) {
      for (std::size_t k = 0; k < columns.size(); ++k)
        FRINGE_RETURN_IF_ERROR(
            shoot(columns[k], structuredLightFile(spec.columnSet(), true, int(k))));
      for (std::size_t k = 0; k < rows.size(); ++k)
        FRINGE_RETURN_IF_ERROR(shoot(rows[k], structuredLightFile(spec.rowSet(), false, int(k))));
    }
    spec.views.push_back(view);
    session.poses.push_back(*pose);
  }
  FRINGE_RETURN_IF_ERROR(writeSessionSpec(dir, spec));
  return session;
}

Result<SessionSpec> renderCheckView(const VirtualSessionOptions& options, const BoardPose& pose,
                                    const std::filesystem::path& dir) {
  FRINGE_RETURN_IF_ERROR(io::prepareOutputDirectory(dir.string()));
  SessionSpec spec;
  spec.board = options.board;
  spec.projector_width = options.truth.projector.width;
  spec.projector_height = options.truth.projector.height;
  spec.period = options.period;
  auto white = renderBoardView(options, pose, nullptr, 0);
  if (!white) return white.status();
  FRINGE_RETURN_IF_ERROR(writeGrey(dir / "board.png", *white));
  auto set = decode::generatePatternSet(spec.columnSet());
  if (!set) return set.status();
  for (std::size_t k = 0; k < set->size(); ++k) {
    auto frame = renderBoardView(options, pose, &(*set)[k], int(k) + 1);
    if (!frame) return frame.status();
    FRINGE_RETURN_IF_ERROR(
        writeGrey(dir / structuredLightFile(spec.columnSet(), true, int(k)), *frame));
  }
  return spec;
}

}  // namespace fringe::calibrate
