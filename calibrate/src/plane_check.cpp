// Flatness and scale of a scanned board; see plane_check.h.
#include "fringe/calibrate/plane_check.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "fringe/decode/metric_decoder.h"

namespace fringe::calibrate {

Result<PlaneCheck> checkPlane(const decode::RigCalibration& rig, const SessionSpec& spec,
                              const std::filesystem::path& view_dir, float noise_threshold) {
  auto board_image = loadGrey8(view_dir / "board.png");
  if (!board_image) return board_image.status();
  if (board_image->width() != rig.camera.width || board_image->height() != rig.camera.height)
    return badInput((view_dir / "board.png").string() + " is " +
                    std::to_string(board_image->width()) + "x" +
                    std::to_string(board_image->height()) + " but the calibrated camera is " +
                    std::to_string(rig.camera.width) + "x" + std::to_string(rig.camera.height));
  auto detection = detectBoard(spec.board, board_image->cview());
  if (!detection) return detection.status().withContext((view_dir / "board.png").string());
  decode::PatternSetSpec set = spec.columnSet();
  set.projector_width = rig.projector.width;
  set.projector_height = rig.projector.height;
  std::vector<Image<uint8_t>> frames;
  for (int i = 0; i < set.frameCount(); ++i) {
    auto frame = loadGrey8(view_dir / structuredLightFile(set, true, i));
    if (!frame) return frame.status();
    frames.push_back(std::move(frame.value()));
  }
  decode::MetricDecodeOptions options;
  options.patterns = set;
  options.noise_threshold = noise_threshold;
  options.z_min = 100;
  options.z_max = 10000;
  decode::MetricDecoder decoder;
  FRINGE_RETURN_IF_ERROR(decoder.prepare(rig, options));
  std::vector<ImageView<const uint8_t>> views;
  for (const auto& f : frames) views.push_back(f.cview());
  FRINGE_RETURN_IF_ERROR(decoder.decode(views));
  const auto& r = decoder.result();

  // Points inside the board's corner hull.
  std::vector<cv::Point2f> hull_points;
  cv::convexHull(detection->image, hull_points);
  std::vector<cv::Point> hull;
  for (const auto& p : hull_points) hull.emplace_back(int(std::lround(p.x)), int(std::lround(p.y)));
  cv::Mat mask = cv::Mat::zeros(rig.camera.height, rig.camera.width, CV_8U);
  cv::fillConvexPoly(mask, hull, cv::Scalar(255));
  std::vector<Eigen::Vector3d> points;
  for (int y = 0; y < r.height; ++y) {
    for (int x = 0; x < r.width; ++x) {
      if (mask.at<uint8_t>(y, x) == 0 || !std::isfinite(r.depth.at(x, y))) continue;
      points.emplace_back(r.x.at(x, y), r.y.at(x, y), r.depth.at(x, y));
    }
  }
  if (points.size() < 100)
    return badInput(
        view_dir.string() + ": only " + std::to_string(points.size()) +
        " decoded points on the board (is it lit by the projector, and the exposure right?)");
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : points) centroid += p;
  centroid /= double(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& p : points) scatter += (p - centroid) * (p - centroid).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(scatter, Eigen::ComputeFullU);
  Eigen::Vector3d normal = svd.matrixU().col(2);
  if (normal.z() > 0) normal = -normal;
  std::vector<double> distances;
  for (const auto& p : points) distances.push_back(std::fabs(normal.dot(p - centroid)));
  PlaneCheck check;
  check.points = int(points.size());
  // Robust: pixels straddling a black/white edge of the print mix two phases and stand off the
  // plane by a millimetre or two; they are the p99, not the surface's noise.
  std::vector<double> sorted = distances;
  std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(sorted.size() / 2),
                   sorted.end());
  check.flatness_rms_mm = 1.4826 * sorted[sorted.size() / 2];
  const auto k = std::size_t(0.99 * double(distances.size() - 1));
  std::nth_element(distances.begin(), distances.begin() + std::ptrdiff_t(k), distances.end());
  check.flatness_p99_mm = distances[k];
  const double plane_d = normal.dot(centroid);
  check.distance_mm = plane_d / normal.z();  // where the optical axis meets the plane
  check.tilt_degrees =
      std::acos(std::min(1.0, std::fabs(normal.z()))) * 180.0 / 3.14159265358979323846;

  // Corners on the scanned plane, then the best similarity onto the printed grid.
  Eigen::Matrix3Xd measured(3, detection->image.size()), printed(3, detection->image.size());
  for (std::size_t i = 0; i < detection->image.size(); ++i) {
    const Eigen::Vector2d n =
        rig.camera.pixelToNormalised(Eigen::Vector2d(detection->image[i].x, detection->image[i].y));
    const Eigen::Vector3d ray(n.x(), n.y(), 1.0);
    measured.col(Eigen::Index(i)) = (plane_d / normal.dot(ray)) * ray;
    const auto& o = detection->object[i];
    printed.col(Eigen::Index(i)) = Eigen::Vector3d(o.x, o.y, o.z);
  }
  const Eigen::Matrix4d similarity = Eigen::umeyama(printed, measured, true);
  const double scale = similarity.block<3, 3>(0, 0).col(0).norm();
  double corner2 = 0;
  for (Eigen::Index i = 0; i < printed.cols(); ++i) {
    const Eigen::Vector3d mapped =
        similarity.block<3, 3>(0, 0) * printed.col(i) + similarity.block<3, 1>(0, 3);
    corner2 += (mapped - measured.col(i)).squaredNorm();
  }
  check.corners = int(printed.cols());
  check.scale_error_percent = (scale - 1.0) * 100.0;
  check.corner_rms_mm = std::sqrt(corner2 / double(printed.cols()));
  return check;
}

}  // namespace fringe::calibrate
