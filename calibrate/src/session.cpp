// Calibration sessions: the folder, view screening, and the calibration run; see session.h.
#include "fringe/calibrate/session.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "fringe/decode/metric_decoder.h"
#include "fringe/io/atomic_file.h"
#include "fringe/io/image_io.h"

namespace fringe::calibrate {
namespace {

std::string format(const char* fmt, double a, double b = 0, double c = 0) {
  char buffer[512];
  std::snprintf(buffer, sizeof(buffer), fmt, a, b, c);
  return buffer;
}

bool excluded(const CalibrationOptions& options, const std::string& name) {
  return std::find(options.exclude.begin(), options.exclude.end(), name) != options.exclude.end();
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Absolute projector coordinates of one structured-light set, NaN where not decoded.
Result<Image<float>> decodeCoordinates(const std::filesystem::path& view_dir,
                                       const decode::PatternSetSpec& set, bool columns, int width,
                                       int height, const CalibrationOptions& options) {
  std::vector<Image<uint8_t>> frames;
  for (int i = 0; i < set.frameCount(); ++i) {
    const auto path = view_dir / structuredLightFile(set, columns, i);
    auto image = loadGrey8(path);
    if (!image) return image.status();
    if (image->width() != width || image->height() != height)
      return badInput(path.string() + " is " + std::to_string(image->width()) + "x" +
                      std::to_string(image->height()) + ", unlike the view's board.png");
    frames.push_back(std::move(image.value()));
  }
  decode::RigCalibration nominal = decode::defaultVirtualRig(width, height);
  nominal.projector.width = set.projector_width;
  nominal.projector.height = set.projector_height;
  nominal.projector.cx = 0.5 * (set.projector_width - 1);
  nominal.projector.cy = 0.5 * (set.projector_height - 1);
  nominal.response = options.response;
  decode::MetricDecodeOptions decode_options;
  decode_options.patterns = set;
  decode_options.coordinates_only = true;
  decode_options.noise_threshold = options.noise_threshold;
  decode::MetricDecoder decoder;
  FRINGE_RETURN_IF_ERROR(decoder.prepare(nominal, decode_options));
  std::vector<ImageView<const uint8_t>> views;
  for (const auto& f : frames) views.push_back(f.cview());
  FRINGE_RETURN_IF_ERROR(decoder.decode(views).withContext(view_dir.string()));
  const auto& coordinate = decoder.result().coordinate;
  Image<float> out(width, height);
  for (int y = 0; y < height; ++y)
    std::copy(coordinate.row(y), coordinate.row(y) + width, out.row(y));
  return out;
}

nlohmann::json viewErrorsJson(const std::vector<ViewError>& views) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& v : views)
    a.push_back({{"view", v.name}, {"rms_px", v.rms_px}, {"points", v.points}});
  return a;
}

nlohmann::json lensJson(const decode::LensModel& lens) {
  return {{"width", lens.width},
          {"height", lens.height},
          {"fx", lens.fx},
          {"fy", lens.fy},
          {"cx", lens.cx},
          {"cy", lens.cy},
          {"distortion", lens.distortion}};
}

}  // namespace

const char* toString(ProjectorMethod method) {
  return method == ProjectorMethod::kHomography ? "homography" : "inverse-camera";
}

decode::PatternSetSpec SessionSpec::columnSet() const {
  decode::PatternSetSpec set;
  set.method = decode::AbsoluteMethod::kGrayCode;
  set.orientation = decode::FringeOrientation::kVertical;
  set.projector_width = projector_width;
  set.projector_height = projector_height;
  set.period = period;
  set.gray_inverse = true;
  return set;
}

decode::PatternSetSpec SessionSpec::rowSet() const {
  decode::PatternSetSpec set = columnSet();
  set.orientation = decode::FringeOrientation::kHorizontal;
  return set;
}

std::vector<std::string> SessionSpec::check() const {
  std::vector<std::string> problems = board.check();
  if (projector_width < 16 || projector_height < 16 || projector_width > 16384 ||
      projector_height > 16384)
    problems.push_back("projector size must be 16-16384 pixels each way");
  if (!(period >= 4 && period <= 1024))
    problems.push_back("fringe period must be 4-1024 projector pixels");
  if (checker.squares_x < 3 || checker.squares_y < 3 || checker.square_px < 4)
    problems.push_back(
        "the projected checker needs 3 or more squares each way of 4 or more pixels");
  std::set<std::string> names;
  for (const auto& v : views) {
    if (v.name.empty() || v.name.find('/') != std::string::npos || v.name == "." || v.name == "..")
      problems.push_back("view name \"" + v.name + "\" is not a plain folder name");
    if (!names.insert(v.name).second) problems.push_back("view " + v.name + " is listed twice");
  }
  return problems;
}

std::string structuredLightFile(const decode::PatternSetSpec& set, bool columns, int index) {
  return std::string(columns ? "col-" : "row-") + set.frameName(index) + ".png";
}

Status writeSessionSpec(const std::filesystem::path& dir, const SessionSpec& spec) {
  nlohmann::json j;
  j["format"] = "fringe-calibration-session";
  j["version"] = 1;
  j["board"] = spec.board.toString();
  j["projector"] = {spec.projector_width, spec.projector_height};
  j["period"] = spec.period;
  j["checker"] = {{"squares", {spec.checker.squares_x, spec.checker.squares_y}},
                  {"square_px", spec.checker.square_px}};
  j["views"] = nlohmann::json::array();
  for (const auto& v : spec.views)
    j["views"].push_back(
        {{"name", v.name}, {"checker_origin", {v.checker_origin.x, v.checker_origin.y}}});
  return io::writeFileAtomically((dir / "session.json").string(), j.dump(2) + "\n");
}

Result<SessionSpec> readSessionSpec(const std::filesystem::path& dir) {
  const auto path = dir / "session.json";
  std::ifstream in(path);
  if (!in)
    return notFound("no session.json in " + dir.string() +
                    " (a session folder is written by fringe calibrate "
                    "system --save-session or the live capture)");
  SessionSpec spec;
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    if (j.value("format", "") != "fringe-calibration-session")
      return badInput(path.string() + " is not a Fringe calibration session");
    if (j.value("version", 0) != 1)
      return badInput(path.string() + ": session version " + std::to_string(j.value("version", 0)) +
                      " (this Fringe reads version 1)");
    auto board = parseBoardSpec(j.at("board").get<std::string>());
    if (!board) return board.status().withContext(path.string());
    spec.board = *board;
    spec.projector_width = j.at("projector").at(0).get<int>();
    spec.projector_height = j.at("projector").at(1).get<int>();
    spec.period = j.at("period").get<double>();
    spec.checker.squares_x = j.at("checker").at("squares").at(0).get<int>();
    spec.checker.squares_y = j.at("checker").at("squares").at(1).get<int>();
    spec.checker.square_px = j.at("checker").at("square_px").get<int>();
    for (const auto& v : j.at("views")) {
      SessionView view;
      view.name = v.at("name").get<std::string>();
      if (v.contains("checker_origin")) {
        view.checker_origin = {v["checker_origin"].at(0).get<int>(),
                               v["checker_origin"].at(1).get<int>()};
      }
      spec.views.push_back(view);
    }
  } catch (const nlohmann::json::exception& e) {
    return badInput(path.string() + ": " + e.what());
  }
  if (auto problems = spec.check(); !problems.empty())
    return badInput(path.string() + ": " + joinProblems(problems));
  return spec;
}

Result<Image<uint8_t>> loadGrey8(const std::filesystem::path& path) {
  auto loaded = io::loadImage(path.string());
  if (!loaded) return loaded.status();
  if (loaded->bit_depth == 8) return std::move(loaded->luma8);
  Image<uint8_t> out(loaded->width, loaded->height);
  for (int y = 0; y < loaded->height; ++y) {
    const uint16_t* in = loaded->luma16.row(y);
    uint8_t* o = out.row(y);
    for (int x = 0; x < loaded->width; ++x) o[x] = uint8_t(in[x] >> 8);
  }
  return out;
}

Result<std::vector<NamedImage>> loadBoardImages(const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return notFound("no folder " + dir.string());
  std::vector<std::pair<std::string, std::filesystem::path>> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (entry.is_directory() && std::filesystem::exists(entry.path() / "board.png")) {
      files.emplace_back(entry.path().filename().string(), entry.path() / "board.png");
    } else if (entry.is_regular_file() && io::isImageFileName(entry.path().filename().string())) {
      files.emplace_back(entry.path().stem().string(), entry.path());
    }
  }
  if (ec) return ioError("cannot read " + dir.string() + ": " + ec.message());
  std::sort(files.begin(), files.end());
  if (files.empty())
    return notFound("no board images in " + dir.string() + " (PNG/JPEG/TIFF, or VIEW/board.png)");
  std::vector<NamedImage> images;
  for (const auto& [name, path] : files) {
    auto image = loadGrey8(path);
    if (!image) return image.status();
    if (!images.empty() && (image->width() != images[0].pixels.width() ||
                            image->height() != images[0].pixels.height()))
      return badInput(path.string() + " is " + std::to_string(image->width()) + "x" +
                      std::to_string(image->height()) + " but " + images[0].name + " is " +
                      std::to_string(images[0].pixels.width()) + "x" +
                      std::to_string(images[0].pixels.height()) + ": one camera, one size");
    images.push_back({name, std::move(image.value())});
  }
  return images;
}

ViewScreener::ViewScreener(int width, int height, const ViewScreenOptions& options)
    : options_(options), coverage_(width, height) {
  if (options_.min_motion_px <= 0) options_.min_motion_px = 0.015 * std::hypot(width, height);
}

std::string ViewScreener::offer(const std::string& name, const BoardDetection& detection) {
  if (int(detection.image.size()) < options_.min_corners)
    return format("only %.0f corners found (need %.0f): show more of the board",
                  double(detection.image.size()), double(options_.min_corners));
  if (detection.sharpness > options_.max_blur_px)
    return format("blurred (edges %.1f px wide, limit %.1f): hold the board still, or focus",
                  detection.sharpness, options_.max_blur_px);
  for (const auto& a : accepted_) {
    double sum = 0;
    int shared = 0;
    for (std::size_t i = 0; i < detection.ids.size(); ++i) {
      const auto it = std::find(a.ids.begin(), a.ids.end(), detection.ids[i]);
      if (it == a.ids.end()) continue;
      const cv::Point2f d = detection.image[i] - a.image[std::size_t(it - a.ids.begin())];
      sum += std::hypot(d.x, d.y);
      ++shared;
    }
    if (shared * 2 >= int(detection.ids.size()) && sum / shared < options_.min_motion_px)
      return "a duplicate of " + a.name +
             format(" (corners %.1f px from it): move or tilt the board between views",
                    sum / shared);
  }
  accepted_.push_back({name, detection.ids, detection.image});
  coverage_.add(detection.image);
  return "";
}

std::vector<std::string> CalibrationOptions::check() const {
  std::vector<std::string> problems = camera_fit.check();
  // Both fits usually share their settings: a problem they share is said once.
  for (auto& p : projector_fit.check())
    if (std::find(problems.begin(), problems.end(), p) == problems.end()) problems.push_back(p);
  for (auto& p : homography.check()) problems.push_back(p);
  if (!(screen.max_blur_px >= 0.1 && screen.max_blur_px <= 50))
    problems.push_back("the blur limit must be 0.1..50 pixels");
  if (!(noise_threshold >= 0 && noise_threshold < 255))
    problems.push_back("noise threshold must be 0-255");
  for (auto& p : response.check()) problems.push_back("response: " + p);
  return problems;
}

namespace {

struct ScreenedView {
  std::string name;
  BoardDetection detection;
  std::size_t report_index = 0;
};

// Detects and screens every image; the accepted ones, in order.
std::vector<ScreenedView> screenViews(const BoardSpec& board, const std::vector<NamedImage>& images,
                                      const CalibrationOptions& options,
                                      CalibrationReport& report) {
  std::vector<ScreenedView> accepted;
  if (images.empty()) return accepted;
  ViewScreener screener(images[0].pixels.width(), images[0].pixels.height(), options.screen);
  for (const auto& image : images) {
    ViewReport r;
    r.name = image.name;
    if (excluded(options, image.name)) {
      r.note = "left out (--exclude)";
      report.views.push_back(r);
      continue;
    }
    auto detection = detectBoard(board, image.pixels.cview());
    if (!detection) {
      r.note = detection.status().message();
      report.views.push_back(r);
      continue;
    }
    r.corners = int(detection->image.size());
    r.blur_px = detection->sharpness;
    r.saturated = saturatedShare(image.pixels.cview(), detection->image);
    const std::string verdict = screener.offer(image.name, *detection);
    if (!verdict.empty()) {
      r.note = verdict;
      report.views.push_back(r);
      continue;
    }
    r.camera = true;
    report.views.push_back(r);
    accepted.push_back({image.name, std::move(detection.value()), report.views.size() - 1});
  }
  return accepted;
}

Result<LensFit> fitCameraLens(const std::vector<ScreenedView>& views, int width, int height,
                              const CalibrationOptions& options) {
  std::vector<ViewPoints> points;
  for (const auto& v : views) points.push_back({v.name, v.detection.object, v.detection.image});
  return fitLens("camera", points, width, height, options.camera_fit);
}

void addWarnings(std::vector<std::string>& to, const std::vector<std::string>& from) {
  to.insert(to.end(), from.begin(), from.end());
}

}  // namespace

Result<CalibrationReport> calibrateCamera(const BoardSpec& board,
                                          const std::vector<NamedImage>& images,
                                          const CalibrationOptions& options) {
  if (auto problems = options.check(); !problems.empty()) return invalidArgument(joinProblems(problems));
  if (images.empty()) return badInput("no images");
  CalibrationReport report;
  const int width = images[0].pixels.width(), height = images[0].pixels.height();
  const auto views = screenViews(board, images, options, report);
  auto fit = fitCameraLens(views, width, height, options);
  if (!fit) return fit.status();
  report.camera = std::move(fit.value());
  report.has_camera = true;
  report.rig.camera = report.camera.lens;
  addWarnings(report.warnings, report.camera.warnings);
  return report;
}

Result<CalibrationReport> calibrateSession(const std::filesystem::path& dir,
                                           const SessionSpec& spec, const decode::LensModel* camera,
                                           const CalibrationOptions& options) {
  if (auto problems = options.check(); !problems.empty()) return invalidArgument(joinProblems(problems));
  if (auto problems = spec.check(); !problems.empty()) return invalidArgument(joinProblems(problems));
  if (spec.views.empty()) return badInput(dir.string() + ": the session lists no views");
  std::vector<NamedImage> boards;
  for (const auto& v : spec.views) {
    auto image = loadGrey8(dir / v.name / "board.png");
    if (!image) return image.status();
    if (!boards.empty() && (image->width() != boards[0].pixels.width() ||
                            image->height() != boards[0].pixels.height()))
      return badInput((dir / v.name / "board.png").string() +
                      " differs in size from the first view's");
    boards.push_back({v.name, std::move(image.value())});
  }
  const int width = boards[0].pixels.width(), height = boards[0].pixels.height();
  if (camera != nullptr && (camera->width != width || camera->height != height))
    return badInput("the given camera calibration is " + std::to_string(camera->width) + "x" +
                    std::to_string(camera->height) + " but the session's images are " +
                    std::to_string(width) + "x" + std::to_string(height));
  CalibrationReport report;
  const auto views = screenViews(spec.board, boards, options, report);
  decode::LensModel camera_lens;
  if (camera != nullptr) {
    camera_lens = *camera;
  } else {
    auto fit = fitCameraLens(views, width, height, options);
    if (!fit) return fit.status();
    report.camera = std::move(fit.value());
    report.has_camera = true;
    camera_lens = report.camera.lens;
    addWarnings(report.warnings, report.camera.warnings);
  }

  std::vector<StereoView> stereo_views;
  std::vector<double> waves;
  const auto columns = spec.columnSet(), rows = spec.rowSet();
  for (const auto& v : views) {
    ViewReport& r = report.views[v.report_index];
    const auto view_dir = dir / v.name;
    if (r.saturated > options.saturation_warning) {
      report.warnings.push_back(
          "view " + v.name +
          format(": %.0f%% of the board's pixels are saturated under the projector's white: "
                 "lower the camera's exposure or gain (or the projector's brightness)",
                 100.0 * r.saturated));
    }
    Result<StereoView> correspondences = badInput("no method");
    if (options.method == ProjectorMethod::kHomography) {
      auto u = decodeCoordinates(view_dir, columns, true, width, height, options);
      if (!u) return u.status();
      auto pv = decodeCoordinates(view_dir, rows, false, width, height, options);
      if (!pv) return pv.status();
      ProjectorCornerStats stats;
      correspondences = projectorCornersByHomography(v.name, v.detection, u->cview(), pv->cview(),
                                                     spec.period, options.homography, &stats);
      r.homography_residual_px = stats.residual_rms_px;
      r.wave_px = stats.wave_px;
      if (correspondences) waves.push_back(stats.wave_px);
    } else {
      auto black = loadGrey8(view_dir / "black.png");
      if (!black) return black.status();
      auto lit = loadGrey8(view_dir / "checker.png");
      if (!lit) return lit.status();
      if (lit->width() != width || lit->height() != height || black->width() != width ||
          black->height() != height)
        return badInput(view_dir.string() +
                        ": checker.png and black.png must be the size of board.png");
      // What the projector added: the printed board and the ambient light cancel.
      Image<uint8_t> difference(width, height);
      for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
          difference.at(x, y) = uint8_t(std::max(0, lit->at(x, y) - black->at(x, y)));
      ProjectedChecker checker = spec.checker;
      for (const auto& sv : spec.views)
        if (sv.name == v.name) checker.origin = sv.checker_origin;
      auto projected = detectProjectedChecker(checker, difference.cview());
      if (projected) {
        correspondences =
            projectorCornersByInverseCamera(v.name, v.detection, *projected, checker, camera_lens);
      } else {
        correspondences = projected.status();
      }
    }
    if (!correspondences) {
      r.note = correspondences.status().message();
      continue;
    }
    r.projector = true;
    stereo_views.push_back(std::move(correspondences.value()));
  }
  if (!waves.empty() && median(waves) > options.wavy_warning_px) {
    report.warnings.push_back(
        format("projector: the decoded projector coordinates wave by %.2f px at three times the "
               "fringe frequency (a corrected response leaves under %.2f): the projector's "
               "gamma distorts the phase; run fringe calibrate response first and pass its file "
               "with --calib",
               median(waves), options.wavy_warning_px));
  }
  std::vector<ViewPoints> projector_points;
  for (const auto& s : stereo_views) projector_points.push_back({s.name, s.object, s.projector});
  if (int(projector_points.size()) < options.projector_fit.min_views) {
    // Say why the views failed: the fit's own message would only count them.
    for (const auto& r : report.views) {
      if (r.camera && !r.projector && !r.note.empty())
        return badInput("projector: " + std::to_string(projector_points.size()) + " of " +
                        std::to_string(views.size()) + " views gave projector points (need " +
                        std::to_string(options.projector_fit.min_views) + "); " + r.note);
    }
  }
  auto projector_fit = fitLens("projector", projector_points, spec.projector_width,
                               spec.projector_height, options.projector_fit);
  if (!projector_fit) return projector_fit.status();
  report.projector = std::move(projector_fit.value());
  report.has_projector = true;
  addWarnings(report.warnings, report.projector.warnings);
  auto stereo = fitStereo(
      stereo_views, camera_lens, report.projector.lens,
      options.refine_all && options.method == ProjectorMethod::kHomography && camera == nullptr);
  if (!stereo) return stereo.status();
  report.stereo = std::move(stereo.value());
  addWarnings(report.warnings, report.stereo.warnings);
  report.rig = report.stereo.rig;
  return report;
}

std::vector<std::string> CalibrationReport::summary() const {
  std::vector<std::string> lines;
  auto lens_lines = [&](const char* device, const LensFit& fit) {
    const auto& l = fit.lens;
    lines.push_back(std::string(device) +
                    format(": fx %.2f fy %.2f (+-%.2f px)", l.fx, l.fy, fit.fx_std) +
                    format(", principal point %.2f, %.2f (+-%.2f px)", l.cx, l.cy,
                           std::max(fit.cx_std, fit.cy_std)));
    lines.push_back(
        std::string("  distortion k1 ") +
        format("%.5f k2 %.5f p1 %.6f", l.distortion[0], l.distortion[1], l.distortion[2]) +
        format(" p2 %.6f k3 %.5f", l.distortion[3], l.distortion[4]));
    lines.push_back(format("  reprojection error %.3f px rms over %.0f views", fit.rms_px,
                           double(fit.views.size())));
    std::string per_view = "  per view:";
    for (const auto& v : fit.views) per_view += " " + v.name + format(" %.2f", v.rms_px);
    lines.push_back(per_view);
    lines.push_back(std::string("  coverage of the ") + device +
                    format(" image: %.0f%% of cells", 100.0 * fit.coverage.fraction()));
    for (const auto& row : fit.coverage.ascii()) lines.push_back("    " + row);
  };
  for (const auto& v : views) {
    std::string line = "view " + v.name + ": ";
    if (v.camera) {
      line += format("%.0f corners, blur %.2f px", double(v.corners), v.blur_px);
      if (has_projector) line += v.projector ? ", projector ok" : ", projector: " + v.note;
      if (v.homography_residual_px > 0)
        line += format(", homography residual %.3f px, wave %.3f px", v.homography_residual_px,
                       v.wave_px);
    } else {
      line += "not used: " + v.note;
    }
    lines.push_back(line);
  }
  if (has_camera) lens_lines("camera", camera);
  if (has_projector) {
    lens_lines("projector", projector);
    const Eigen::Vector3d c = rig.projectorCentre();
    lines.push_back(format("stereo: reprojection error %.3f px rms (camera %.3f, projector %.3f)",
                           stereo.rms_px, stereo.camera_rms_px, stereo.projector_rms_px));
    lines.push_back(
        format("  projector centre in the camera frame: %.1f, %.1f, %.1f mm", c.x(), c.y(), c.z()) +
        format(", baseline %.1f mm", rig.T.norm()));
  }
  for (const auto& w : warnings) lines.push_back("warning: " + w);
  return lines;
}

std::string CalibrationReport::json() const {
  nlohmann::json j;
  j["views"] = nlohmann::json::array();
  for (const auto& v : views) {
    j["views"].push_back({{"name", v.name},
                          {"camera", v.camera},
                          {"projector", v.projector},
                          {"note", v.note},
                          {"corners", v.corners},
                          {"blur_px", v.blur_px},
                          {"saturated", v.saturated},
                          {"homography_residual_px", v.homography_residual_px},
                          {"wave_px", v.wave_px}});
  }
  auto lens = [](const LensFit& fit) {
    nlohmann::json l = lensJson(fit.lens);
    l["rms_px"] = fit.rms_px;
    l["per_view"] = viewErrorsJson(fit.views);
    l["std_px"] = {fit.fx_std, fit.fy_std, fit.cx_std, fit.cy_std};
    l["coverage"] = fit.coverage.fraction();
    l["coverage_map"] = fit.coverage.ascii();
    return l;
  };
  if (has_camera) j["camera"] = lens(camera);
  if (has_projector) {
    j["projector"] = lens(projector);
    j["stereo"] = {{"rms_px", stereo.rms_px},
                   {"camera_rms_px", stereo.camera_rms_px},
                   {"projector_rms_px", stereo.projector_rms_px},
                   {"camera_per_view", viewErrorsJson(stereo.camera_views)},
                   {"projector_per_view", viewErrorsJson(stereo.projector_views)},
                   {"T_mm", {rig.T.x(), rig.T.y(), rig.T.z()}}};
  }
  j["warnings"] = warnings;
  return j.dump(2) + "\n";
}

}  // namespace fringe::calibrate
