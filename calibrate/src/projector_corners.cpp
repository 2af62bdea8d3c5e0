// Projector correspondences by local homographies and by the inverse camera; see
// projector_corners.h.
#include "fringe/calibrate/projector_corners.h"

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace fringe::calibrate {
namespace {
constexpr double kTwoPi = 6.283185307179586;
}  // namespace

std::vector<std::string> LocalHomographyOptions::check() const {
  std::vector<std::string> problems;
  if (half_window < 3 || half_window > 200)
    problems.push_back("the homography window must be 3-200 pixels each side");
  if (min_pixels < 8) problems.push_back("a homography window needs at least 8 decoded pixels");
  if (!(outlier_px > 0.05 && outlier_px < 100))
    problems.push_back("the homography outlier distance must be 0.05-100 px");
  return problems;
}

Result<StereoView> projectorCornersByHomography(const std::string& name,
                                                const BoardDetection& board,
                                                ImageView<const float> u, ImageView<const float> v,
                                                double period,
                                                const LocalHomographyOptions& options,
                                                ProjectorCornerStats* stats) {
  if (auto problems = options.check(); !problems.empty()) return invalidArgument(joinProblems(problems));
  StereoView view;
  view.name = name;
  ProjectorCornerStats s;
  double residual_sum = 0;
  std::size_t residual_count = 0;
  double wave[4] = {0, 0, 0, 0};
  std::vector<cv::Point2f> camera, projector;
  for (std::size_t k = 0; k < board.image.size(); ++k) {
    const cv::Point2f c = board.image[k];
    camera.clear();
    projector.clear();
    const int x0 = int(std::lround(c.x)), y0 = int(std::lround(c.y));
    for (int y = y0 - options.half_window; y <= y0 + options.half_window; ++y) {
      if (y < 0 || y >= u.height()) continue;
      for (int x = x0 - options.half_window; x <= x0 + options.half_window; ++x) {
        if (x < 0 || x >= u.width()) continue;
        const float pu = u.at(x, y), pv = v.at(x, y);
        if (!std::isfinite(pu) || !std::isfinite(pv)) continue;
        // Relative to the corner: keeps the least-squares system well conditioned.
        camera.emplace_back(float(x) - c.x, float(y) - c.y);
        projector.emplace_back(pu, pv);
      }
    }
    if (int(camera.size()) < options.min_pixels) {
      ++s.dropped;
      continue;
    }
    // Robust: a pixel whose Gray code was misread (at a stripe edge, on a speck) is off by a
    // whole fringe period and would drag a least-squares fit. Least squares, drop what lies
    // beyond 4 px, refit, drop what lies beyond outlier_px, refit: a few percent of such
    // pixels cannot move the first fit by more than a fraction of a pixel, so nothing good is
    // dropped, and it costs three small solves instead of RANSAC's thousands.
    std::vector<uint8_t> inlier(camera.size(), 1);
    cv::Mat H;
    std::vector<cv::Point2f> mapped, fit_from, fit_to;
    for (const double limit : {4.0, options.outlier_px, 0.0}) {
      fit_from.clear();
      fit_to.clear();
      for (std::size_t i = 0; i < camera.size(); ++i) {
        if (!inlier[i]) continue;
        fit_from.push_back(camera[i]);
        fit_to.push_back(projector[i]);
      }
      if (fit_from.size() < 8) break;
      H = cv::findHomography(fit_from, fit_to, 0);
      if (H.empty() || limit == 0.0) break;
      cv::perspectiveTransform(camera, mapped, H);
      for (std::size_t i = 0; i < camera.size(); ++i)
        inlier[i] = cv::norm(mapped[i] - projector[i]) <= limit ? 1 : 0;
    }
    if (H.empty() || int(fit_from.size()) < options.min_pixels) {
      ++s.dropped;
      continue;
    }
    cv::perspectiveTransform(camera, mapped, H);
    for (std::size_t i = 0; i < mapped.size(); ++i) {
      if (!inlier[i]) {
        ++s.outliers;
        continue;
      }
      const cv::Point2f d = mapped[i] - projector[i];
      residual_sum += double(d.dot(d));
      ++residual_count;
      // The wave a response error leaves: the residual along each coded axis against the third
      // harmonic of that axis's fringe phase (three-step phase shifting turns a distorted
      // sinusoid into a phase error at three times the fringe frequency). Noise averages out.
      const double phase_u = 3.0 * kTwoPi * projector[i].x / period,
                   phase_v = 3.0 * kTwoPi * projector[i].y / period;
      wave[0] += d.x * std::sin(phase_u);
      wave[1] += d.x * std::cos(phase_u);
      wave[2] += d.y * std::sin(phase_v);
      wave[3] += d.y * std::cos(phase_v);
    }
    s.pixels += int(mapped.size());
    const double w = H.at<double>(2, 2);
    view.object.push_back(board.object[k]);
    view.camera.push_back(c);
    view.projector.emplace_back(float(H.at<double>(0, 2) / w), float(H.at<double>(1, 2) / w));
    ++s.corners;
  }
  s.residual_rms_px = residual_count > 0 ? std::sqrt(residual_sum / double(residual_count)) : 0.0;
  if (residual_count > 0) {
    const double n = double(residual_count);
    s.wave_px =
        std::max(2.0 / n * std::hypot(wave[0], wave[1]), 2.0 / n * std::hypot(wave[2], wave[3]));
  }
  if (stats != nullptr) *stats = s;
  if (s.corners < 6) {
    return notFound(
        "view " + name + ": only " + std::to_string(s.corners) + " of " +
        std::to_string(board.image.size()) +
        " corners have decoded projector coordinates around them (is the board lit by the "
        "projector, and the exposure right?)");
  }
  return view;
}

Result<StereoView> projectorCornersByInverseCamera(const std::string& name,
                                                   const BoardDetection& printed,
                                                   const std::vector<cv::Point2f>& projected,
                                                   const ProjectedChecker& checker,
                                                   const decode::LensModel& camera) {
  const cv::Mat K = cameraMatrix(camera), D = distortionVector(camera);
  cv::Mat rvec, tvec;
  if (!cv::solvePnP(printed.object, printed.image, K, D, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE))
    return badInput("view " + name + ": the board's pose could not be solved from its corners");
  cv::Mat Rm;
  cv::Rodrigues(rvec, Rm);
  const cv::Vec3d normal(Rm.at<double>(0, 2), Rm.at<double>(1, 2), Rm.at<double>(2, 2));
  const cv::Vec3d origin(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  const double plane_d = normal.dot(origin);
  std::vector<cv::Point2f> normalised;
  cv::undistortPoints(projected, normalised, K, D, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-12));
  const auto projector_corners = checker.corners();
  if (projected.size() != projector_corners.size())
    return badInput("view " + name + ": the projected checker's corners do not match its pattern");
  StereoView view;
  view.name = name;
  for (std::size_t i = 0; i < projected.size(); ++i) {
    const cv::Vec3d ray(normalised[i].x, normalised[i].y, 1.0);
    const double along = normal.dot(ray);
    if (std::fabs(along) < 1e-9) continue;
    const cv::Vec3d X = (plane_d / along) * ray;
    // Into board coordinates: R^T (X - t).
    const cv::Vec3d d = X - origin;
    cv::Vec3d b;
    for (int r = 0; r < 3; ++r)
      b[r] = Rm.at<double>(0, r) * d[0] + Rm.at<double>(1, r) * d[1] + Rm.at<double>(2, r) * d[2];
    view.object.emplace_back(float(b[0]), float(b[1]), 0.0f);
    view.camera.push_back(projected[i]);
    view.projector.push_back(projector_corners[i]);
  }
  return view;
}

double saturatedShare(ImageView<const uint8_t> image, const std::vector<cv::Point2f>& corners,
                      int level) {
  std::vector<cv::Point2f> hull_points;
  cv::convexHull(corners, hull_points);
  std::vector<cv::Point> hull;
  for (const auto& p : hull_points) hull.emplace_back(int(std::lround(p.x)), int(std::lround(p.y)));
  cv::Mat mask = cv::Mat::zeros(image.height(), image.width(), CV_8U);
  cv::fillConvexPoly(mask, hull, cv::Scalar(255));
  uint64_t inside = 0, saturated = 0;
  for (int y = 0; y < image.height(); ++y) {
    const uint8_t* m = mask.ptr<uint8_t>(y);
    const uint8_t* row = image.row(y);
    for (int x = 0; x < image.width(); ++x) {
      if (m[x] == 0) continue;
      ++inside;
      if (row[x] >= level) ++saturated;
    }
  }
  return inside > 0 ? double(saturated) / double(inside) : 0.0;
}

}  // namespace fringe::calibrate
