// Ray-surface triangulation with exact projector distortion; see triangulation.h.
#include "fringe/decode/triangulation.h"

#include <cmath>
#include <limits>

namespace fringe::decode {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

}  // namespace

Status Triangulator::prepare(const RigCalibration& rig, FringeOrientation coded_axis) {
  if (const auto problems = rig.check(); !problems.empty()) {
    return invalidArgument("calibration: " + joinProblems(problems));
  }
  rig_ = rig;
  axis_ = coded_axis;
  width_ = rig.camera.width;
  height_ = rig.camera.height;
  geometry_.reset(kFields * width_, height_);
  exact_projector_ = rig.projector.hasDistortion() ||
                     (coded_axis == FringeOrientation::kVertical && rig.projector.skew != 0.0);
  const bool columns = coded_axis == FringeOrientation::kVertical;
  const Eigen::Vector3d& T = rig.T;
  double worst_beta = 0.0;
  for (int y = 0; y < height_; ++y) {
    float* g = geometry_.row(y);
    for (int x = 0; x < width_; ++x) {
      const Eigen::Vector2d n = rig.camera.pixelToNormalised({double(x), double(y)});
      const Eigen::Vector3d q = rig.R * Eigen::Vector3d(n.x(), n.y(), 1.0);
      // Two points of the epipolar line, at working distances, in projector normalised coords.
      const Eigen::Vector3d p0 = 500.0 * q + T, p1 = 2000.0 * q + T;
      const Eigen::Vector2d e0(p0.x() / p0.z(), p0.y() / p0.z()), e1(p1.x() / p1.z(), p1.y() / p1.z());
      // Line: other = alpha + beta * coded, with `coded` the normalised coordinate along the axis.
      const int c = columns ? 0 : 1, o = columns ? 1 : 0;
      const double dc = e1[c] - e0[c];
      const double beta = std::fabs(dc) < 1e-12 ? 1e12 : (e1[o] - e0[o]) / dc;
      worst_beta = std::max(worst_beta, std::fabs(beta));
      float* f = g + kFields * x;
      f[0] = float(n.x());
      f[1] = float(n.y());
      f[2] = float(columns ? q.x() : q.y());
      f[3] = float(q.z());
      f[4] = float(e0[o] - beta * e0[c]);
      f[5] = float(beta);
    }
  }
  if (worst_beta > 20.0) {
    width_ = height_ = 0;
    return invalidArgument(std::string("the epipolar lines run along the projector ") +
                           (columns ? "columns" : "rows") +
                           ": this rig needs " + (columns ? "horizontal" : "vertical") + " fringes");
  }
  return Status::ok();
}

float Triangulator::depthAt(int x, int y, float coordinate) const {
  const float* f = geometry_.row(y) + kFields * x;
  const LensModel& p = rig_.projector;
  const bool columns = axis_ == FringeOrientation::kVertical;
  const double alpha = f[4], beta = f[5];
  const double focal = columns ? p.fx : p.fy;
  const double centre = columns ? p.cx : p.cy;
  // Newton on the distorted coordinate along the line (x', alpha + beta x').
  double s = (double(coordinate) - centre) / focal;
  if (exact_projector_) {
    for (int i = 0; i < 8; ++i) {
      const Eigen::Vector2d n = columns ? Eigen::Vector2d(s, alpha + beta * s) : Eigen::Vector2d(alpha + beta * s, s);
      const Eigen::Vector2d d = p.distort(n);
      const Eigen::Matrix2d j = p.distortJacobian(n);
      double value, slope;
      if (columns) {
        value = p.fx * d.x() + p.skew * d.y() + p.cx - coordinate;
        slope = p.fx * (j(0, 0) + beta * j(0, 1)) + p.skew * (j(1, 0) + beta * j(1, 1));
      } else {
        value = p.fy * d.y() + p.cy - coordinate;
        slope = p.fy * (j(1, 1) + beta * j(1, 0));
      }
      if (slope == 0.0) return kNaN;
      const double step = value / slope;
      s -= step;
      if (std::fabs(step) < 1e-10) break;
    }
  }
  // s (z_p) = a t + T_axis with z_p = b t + T_z  =>  t = (T_axis - s T_z) / (s b - a).
  const double a = f[2], b = f[3];
  const double t_axis = columns ? rig_.T.x() : rig_.T.y();
  const double denominator = s * b - a;
  if (std::fabs(denominator) < 1e-12) return kNaN;
  const double t = (t_axis - s * rig_.T.z()) / denominator;
  if (!(t > 0.0) || !std::isfinite(t)) return kNaN;
  // In front of the projector too.
  if (b * t + rig_.T.z() <= 0.0) return kNaN;
  return float(t);
}

double Triangulator::coordinateAtDepth(int x, int y, double z) const {
  const Eigen::Vector2d pixel = projectorPixelAtDepth(x, y, z);
  return axis_ == FringeOrientation::kVertical ? pixel.x() : pixel.y();
}

Eigen::Vector2d Triangulator::projectorPixelAtDepth(int x, int y, double z) const {
  const float* f = geometry_.row(y) + kFields * x;
  const Eigen::Vector3d point = z * Eigen::Vector3d(f[0], f[1], 1.0);
  return rig_.projector.project(rig_.R * point + rig_.T);
}

void Triangulator::triangulate(ImageView<const float> coordinate, ImageView<float> depth,
                               ImageView<float> x_mm, ImageView<float> y_mm) const {
  for (int y = 0; y < height_; ++y) {
    const float* c = coordinate.row(y);
    float* d = depth.row(y);
    float* px = x_mm.row(y);
    float* py = y_mm.row(y);
    const float* g = geometry_.row(y);
    for (int x = 0; x < width_; ++x) {
      const float z = std::isfinite(c[x]) ? depthAt(x, y, c[x]) : kNaN;
      d[x] = z;
      px[x] = z * g[kFields * x];
      py[x] = z * g[kFields * x + 1];
    }
  }
}

Eigen::Vector3d triangulateRayRay(const RigCalibration& rig, const Eigen::Vector2d& camera_pixel,
                                  const Eigen::Vector2d& projector_pixel) {
  const Eigen::Vector2d nc = rig.camera.pixelToNormalised(camera_pixel);
  const Eigen::Vector2d np = rig.projector.pixelToNormalised(projector_pixel);
  const Eigen::Vector3d d1 = Eigen::Vector3d(nc.x(), nc.y(), 1.0).normalized();
  const Eigen::Vector3d o2 = rig.projectorCentre();
  const Eigen::Vector3d d2 = (rig.R.transpose() * Eigen::Vector3d(np.x(), np.y(), 1.0)).normalized();
  // Closest points o1 + s d1 and o2 + t d2 with o1 = 0.
  const double b = d1.dot(d2);
  const double denominator = 1.0 - b * b;
  if (denominator < 1e-12) return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  const double d = d1.dot(-o2), e = d2.dot(-o2);
  const double s = (b * e - d) / denominator;
  const double t = (e - b * d) / denominator;
  return 0.5 * (s * d1 + (o2 + t * d2));
}

}  // namespace fringe::decode
