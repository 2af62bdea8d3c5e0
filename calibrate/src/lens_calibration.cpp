// Lens and stereo fitting with diagnostics; see lens_calibration.h.
#include "fringe/calibrate/lens_calibration.h"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>

namespace fringe::calibrate {
namespace {

constexpr double kDegrees = 180.0 / 3.14159265358979323846;

std::string format(const char* fmt, double a, double b = 0, double c = 0) {
  char buffer[512];
  std::snprintf(buffer, sizeof(buffer), fmt, a, b, c);
  return buffer;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
  return v[v.size() / 2];
}

int flagsFor(const LensFitOptions& options) {
  int flags = 0;
  if (!options.fit_k3) flags |= cv::CALIB_FIX_K3;
  if (!options.fit_tangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  return flags;
}

// Board normal in the device frame from the board->image homography with a nominal lens. A
// wrong focal length bends every normal alike, so the angles between views stay meaningful.
Eigen::Vector3d boardNormal(const ViewPoints& view, int width, int height) {
  std::vector<cv::Point2f> planar;
  for (const auto& p : view.object) planar.emplace_back(p.x, p.y);
  const cv::Mat H = cv::findHomography(planar, view.image, 0);
  if (H.empty()) return Eigen::Vector3d::Zero();
  const double f = 1.2 * std::max(width, height);
  Eigen::Matrix3d K_inv;
  K_inv << 1.0 / f, 0, -0.5 * (width - 1) / f, 0, 1.0 / f, -0.5 * (height - 1) / f, 0, 0, 1;
  Eigen::Matrix3d h;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) h(r, c) = H.at<double>(r, c);
  const Eigen::Matrix3d m = K_inv * h;
  Eigen::Vector3d n = m.col(0).normalized().cross(m.col(1).normalized());
  if (n.z() > 0) n = -n;  // facing the device
  return n.normalized();
}

std::vector<ViewError> viewErrors(const std::vector<std::string>& names,
                                  const std::vector<int>& counts, const cv::Mat& per_view,
                                  int column) {
  std::vector<ViewError> errors;
  for (std::size_t i = 0; i < names.size(); ++i)
    errors.push_back({names[i], per_view.at<double>(int(i), column), counts[i]});
  return errors;
}

void flagOutliers(const std::string& device, const std::vector<ViewError>& views, double factor,
                  std::vector<std::string>& warnings) {
  std::vector<double> rms;
  for (const auto& v : views) rms.push_back(v.rms_px);
  const double typical = median(rms);
  for (const auto& v : views) {
    if (v.rms_px > factor * typical && v.rms_px > 0.5) {
      warnings.push_back(
          device + " view " + v.name +
          format(" reprojects with %.2f px rms, %.1fx the median (%.2f px): a misdetected board, "
                 "a bent board or motion blur; look at it, or leave it out with --exclude",
                 v.rms_px, v.rms_px / typical, typical));
    }
  }
}

}  // namespace

CoverageMap::CoverageMap(int image_width, int image_height, int map_cols, int map_rows)
    : cols(map_cols),
      rows(map_rows),
      width(image_width),
      height(image_height),
      counts(std::size_t(map_cols * map_rows), 0) {}

void CoverageMap::add(const std::vector<cv::Point2f>& points) {
  for (const auto& p : points) {
    const int c = int(std::floor((p.x + 0.5) * cols / width)),
              r = int(std::floor((p.y + 0.5) * rows / height));
    if (c >= 0 && r >= 0 && c < cols && r < rows) ++counts[std::size_t(r * cols + c)];
  }
}

double CoverageMap::fraction() const {
  if (counts.empty()) return 0.0;
  return double(std::count_if(counts.begin(), counts.end(), [](int n) { return n > 0; })) /
         double(counts.size());
}

std::vector<std::string> CoverageMap::ascii() const {
  std::vector<std::string> lines;
  for (int r = 0; r < rows; ++r) {
    std::string line;
    for (int c = 0; c < cols; ++c) {
      const int n = counts[std::size_t(r * cols + c)];
      line += n == 0 ? '.' : n >= 10 ? '#' : char('0' + n);
    }
    lines.push_back(line);
  }
  return lines;
}

std::vector<std::string> LensFitOptions::check() const {
  std::vector<std::string> problems;
  if (min_views < 2 || min_views > 1000)
    problems.push_back("the fewest views a lens fit takes must be 2..1000");
  if (!(min_coverage >= 0 && min_coverage <= 1)) problems.push_back("coverage is a fraction 0..1");
  if (!(outlier_factor > 1)) problems.push_back("the outlier factor must be above 1");
  return problems;
}

cv::Mat cameraMatrix(const decode::LensModel& lens) {
  return (cv::Mat_<double>(3, 3) << lens.fx, lens.skew, lens.cx, 0, lens.fy, lens.cy, 0, 0, 1);
}

cv::Mat distortionVector(const decode::LensModel& lens) {
  cv::Mat d(1, 5, CV_64F);
  for (int i = 0; i < 5; ++i) d.at<double>(0, i) = lens.distortion[std::size_t(i)];
  return d;
}

decode::LensModel lensFrom(const cv::Mat& K, const cv::Mat& distortion, int width, int height) {
  decode::LensModel lens;
  lens.width = width;
  lens.height = height;
  lens.fx = K.at<double>(0, 0);
  lens.fy = K.at<double>(1, 1);
  lens.cx = K.at<double>(0, 2);
  lens.cy = K.at<double>(1, 2);
  lens.skew = K.at<double>(0, 1);
  const cv::Mat d = distortion.reshape(1, 1);
  for (int i = 0; i < 5 && i < d.cols; ++i) lens.distortion[std::size_t(i)] = d.at<double>(0, i);
  return lens;
}

Result<PoseDiagnostics> diagnosePoses(const std::string& device,
                                      const std::vector<ViewPoints>& views, int width, int height,
                                      const LensFitOptions& options) {
  PoseDiagnostics d;
  if (int(views.size()) < options.min_views) {
    return badInput(
        device + ": " + std::to_string(views.size()) + (views.size() == 1 ? " view" : " views") +
        " with the board found; a lens needs at least " + std::to_string(options.min_views) +
        " views at different angles (10-20 recommended)");
  }
  std::vector<Eigen::Vector3d> normals;
  for (const auto& v : views) {
    if (v.object.size() < 4)
      return badInput(device + " view " + v.name + ": fewer than 4 board points");
    normals.push_back(boardNormal(v, width, height));
  }
  double tx_min = 1e9, tx_max = -1e9, ty_min = 1e9, ty_max = -1e9;
  for (std::size_t i = 0; i < normals.size(); ++i) {
    for (std::size_t j = i + 1; j < normals.size(); ++j) {
      d.angle_spread_degrees =
          std::max(d.angle_spread_degrees,
                   std::acos(std::clamp(normals[i].dot(normals[j]), -1.0, 1.0)) * kDegrees);
    }
    const double tx = std::atan2(normals[i].y(), -normals[i].z()) * kDegrees;
    const double ty = std::atan2(normals[i].x(), -normals[i].z()) * kDegrees;
    tx_min = std::min(tx_min, tx);
    tx_max = std::max(tx_max, tx);
    ty_min = std::min(ty_min, ty);
    ty_max = std::max(ty_max, ty);
  }
  d.tilt_x_spread_degrees = tx_max - tx_min;
  d.tilt_y_spread_degrees = ty_max - ty_min;
  if (d.angle_spread_degrees < options.min_angle_spread_degrees) {
    return badInput(
        device +
        format(": every view shows the board at the same angle (at most %.1f degrees apart): "
               "moving a board without turning it (pure translation) cannot tell the focal "
               "length from the distance; tilt it 20-40 degrees left, right, up and down",
               d.angle_spread_degrees));
  }
  if (int(views.size()) < options.recommended_views) {
    d.warnings.push_back(device + ": only " + std::to_string(views.size()) + " views; " +
                         std::to_string(options.recommended_views) +
                         " or more at different angles give a reliable distortion fit");
  }
  if (d.angle_spread_degrees < options.warn_angle_spread_degrees) {
    d.warnings.push_back(
        device + format(": the board's orientations span only %.1f degrees: close to pure "
                        "translation, the focal length is poorly determined; tilt it 20-40 degrees",
                        d.angle_spread_degrees));
  } else if (std::min(d.tilt_x_spread_degrees, d.tilt_y_spread_degrees) <
             0.5 * options.warn_angle_spread_degrees) {
    const bool about_y = d.tilt_x_spread_degrees < d.tilt_y_spread_degrees;
    d.warnings.push_back(
        device +
        format(": the board turned about one axis only (%.1f degrees about the other): "
               "tilt it ",
               std::min(d.tilt_x_spread_degrees, d.tilt_y_spread_degrees)) +
        (about_y ? "up and down (top towards and away from you)" : "left and right") + " as well");
  }
  CoverageMap coverage(width, height);
  for (const auto& v : views) coverage.add(v.image);
  if (coverage.fraction() < options.min_coverage) {
    d.warnings.push_back(
        device + format(": the board's points cover %.0f%% of the image; the distortion near the "
                        "edges is extrapolated: hold the board near the corners and edges too",
                        100.0 * coverage.fraction()));
  }
  return d;
}

Result<LensFit> fitLens(const std::string& device, const std::vector<ViewPoints>& views, int width,
                        int height, const LensFitOptions& options) {
  if (auto problems = options.check(); !problems.empty()) return invalidArgument(joinProblems(problems));
  auto diagnostics = diagnosePoses(device, views, width, height, options);
  if (!diagnostics) return diagnostics.status();
  LensFit fit;
  fit.warnings = diagnostics->warnings;
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  std::vector<std::string> names;
  std::vector<int> counts;
  fit.coverage = CoverageMap(width, height);
  for (const auto& v : views) {
    object.push_back(v.object);
    image.push_back(v.image);
    names.push_back(v.name);
    counts.push_back(int(v.object.size()));
    fit.coverage.add(v.image);
  }
  cv::Mat K, D, std_intrinsics, std_extrinsics, per_view;
  try {
    fit.rms_px = cv::calibrateCamera(
        object, image, cv::Size(width, height), K, D, fit.rvecs, fit.tvecs, std_intrinsics,
        std_extrinsics, per_view, flagsFor(options),
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
  } catch (const cv::Exception& e) {
    return badInput(device + ": the lens fit failed (" + e.msg + ")");
  }
  fit.lens = lensFrom(K, D, width, height);
  if (!(std::isfinite(fit.rms_px) && fit.lens.fx > 0 && fit.lens.fy > 0))
    return badInput(device +
                    ": the lens fit did not converge; check the views (--report lists them)");
  fit.fx_std = std_intrinsics.at<double>(0);
  fit.fy_std = std_intrinsics.at<double>(1);
  fit.cx_std = std_intrinsics.at<double>(2);
  fit.cy_std = std_intrinsics.at<double>(3);
  fit.views = viewErrors(names, counts, per_view, 0);
  flagOutliers(device, fit.views, options.outlier_factor, fit.warnings);
  if (fit.rms_px > 1.0) {
    fit.warnings.push_back(
        device + format(": %.2f px rms over all views is high (a good fit is under 0.3 px): "
                        "look at the worst views, the board's flatness and its printed scale",
                        fit.rms_px));
  }
  if (fit.fx_std > 0.005 * fit.lens.fx) {
    fit.warnings.push_back(
        device + format(": the focal length is uncertain by +-%.1f px (%.2f%%): add views with "
                        "the board tilted more, and nearer the image corners",
                        fit.fx_std, 100.0 * fit.fx_std / fit.lens.fx));
  }
  return fit;
}

Result<StereoFit> fitStereo(const std::vector<StereoView>& views, const decode::LensModel& camera,
                            const decode::LensModel& projector, bool refine_all) {
  if (views.size() < 2)
    return badInput("stereo: the projector-camera pose needs at least 2 views, got " +
                    std::to_string(views.size()));
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> camera_points, projector_points;
  std::vector<std::string> names;
  std::vector<int> counts;
  for (const auto& v : views) {
    if (v.object.size() < 4 || v.object.size() != v.camera.size() ||
        v.object.size() != v.projector.size())
      return badInput("stereo view " + v.name +
                      ": needs 4 or more matching board, camera and projector points");
    object.push_back(v.object);
    camera_points.push_back(v.camera);
    projector_points.push_back(v.projector);
    names.push_back(v.name);
    counts.push_back(int(v.object.size()));
  }
  cv::Mat Kc = cameraMatrix(camera), Dc = distortionVector(camera);
  cv::Mat Kp = cameraMatrix(projector), Dp = distortionVector(projector);
  cv::Mat R, T, E, F, per_view;
  StereoFit fit;
  try {
    const auto criteria =
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-12);
    fit.rms_px = cv::stereoCalibrate(object, camera_points, projector_points, Kc, Dc, Kp, Dp,
                                     cv::Size(camera.width, camera.height), R, T, E, F, per_view,
                                     cv::CALIB_FIX_INTRINSIC, criteria);
    if (refine_all) {
      int flags = cv::CALIB_USE_INTRINSIC_GUESS | cv::CALIB_USE_EXTRINSIC_GUESS;
      if (camera.distortion[4] == 0.0 && projector.distortion[4] == 0.0) flags |= cv::CALIB_FIX_K3;
      fit.rms_px = cv::stereoCalibrate(object, camera_points, projector_points, Kc, Dc, Kp, Dp,
                                       cv::Size(camera.width, camera.height), R, T, E, F, per_view,
                                       flags, criteria);
    }
  } catch (const cv::Exception& e) {
    return badInput("stereo: the projector-camera fit failed (" + e.msg + ")");
  }
  if (!std::isfinite(fit.rms_px))
    return badInput("stereo: the projector-camera fit did not converge");
  fit.rig.camera = lensFrom(Kc, Dc, camera.width, camera.height);
  fit.rig.projector = lensFrom(Kp, Dp, projector.width, projector.height);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) fit.rig.R(r, c) = R.at<double>(r, c);
    fit.rig.T(r) = T.at<double>(r);
  }
  fit.camera_views = viewErrors(names, counts, per_view, 0);
  fit.projector_views = viewErrors(names, counts, per_view, 1);
  double sc = 0, sp = 0, n = 0;
  for (std::size_t i = 0; i < views.size(); ++i) {
    sc += fit.camera_views[i].rms_px * fit.camera_views[i].rms_px * counts[i];
    sp += fit.projector_views[i].rms_px * fit.projector_views[i].rms_px * counts[i];
    n += counts[i];
  }
  fit.camera_rms_px = std::sqrt(sc / n);
  fit.projector_rms_px = std::sqrt(sp / n);
  flagOutliers("stereo (camera)", fit.camera_views, 3.0, fit.warnings);
  flagOutliers("stereo (projector)", fit.projector_views, 3.0, fit.warnings);
  // Depth precision scales with baseline / distance; under ~5% the triangulation is weak.
  double distance = 0;
  for (const auto& v : views) {
    std::vector<cv::Point2f> planar;
    cv::Mat rvec, tvec;
    if (cv::solvePnP(v.object, v.camera, Kc, Dc, rvec, tvec)) distance += cv::norm(tvec);
  }
  distance /= double(views.size());
  const double baseline = fit.rig.T.norm();
  if (distance > 0 && baseline < 0.05 * distance) {
    fit.warnings.push_back(
        format("stereo: the baseline (%.0f mm) is only %.1f%% of the working distance "
               "(%.0f mm): depth will be noisy; move the projector further from the camera",
               baseline, 100.0 * baseline / distance, distance));
  }
  return fit;
}

}  // namespace fringe::calibrate
