// Lens and rig models: distortion, its inverse, validation.
#include "fringe/decode/calibration.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <sstream>

namespace fringe::decode {
namespace {

bool finite(double v) { return std::isfinite(v); }

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

bool LensModel::hasDistortion() const {
  for (double k : distortion) {
    if (k != 0.0) return true;
  }
  return false;
}

Eigen::Vector2d LensModel::distort(const Eigen::Vector2d& n) const {
  const auto& [k1, k2, p1, p2, k3] = distortion;
  const double x = n.x(), y = n.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {radial * x + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
          radial * y + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
}

Eigen::Matrix2d LensModel::distortJacobian(const Eigen::Vector2d& n) const {
  const auto& [k1, k2, p1, p2, k3] = distortion;
  const double x = n.x(), y = n.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double dradial_dr2 = k1 + r2 * (2.0 * k2 + 3.0 * r2 * k3);
  Eigen::Matrix2d j;
  j(0, 0) = radial + 2.0 * x * x * dradial_dr2 + 2.0 * p1 * y + 6.0 * p2 * x;
  j(0, 1) = 2.0 * x * y * dradial_dr2 + 2.0 * p1 * x + 2.0 * p2 * y;
  j(1, 0) = 2.0 * x * y * dradial_dr2 + 2.0 * p1 * x + 2.0 * p2 * y;
  j(1, 1) = radial + 2.0 * y * y * dradial_dr2 + 6.0 * p1 * y + 2.0 * p2 * x;
  return j;
}

Eigen::Vector2d LensModel::normalisedToPixel(const Eigen::Vector2d& n) const {
  const Eigen::Vector2d d = distort(n);
  return {fx * d.x() + skew * d.y() + cx, fy * d.y() + cy};
}

Eigen::Vector2d LensModel::pixelToNormalised(const Eigen::Vector2d& pixel) const {
  const double yd = (pixel.y() - cy) / fy;
  const double xd = (pixel.x() - cx - skew * yd) / fx;
  const Eigen::Vector2d target(xd, yd);
  if (!hasDistortion()) return target;
  Eigen::Vector2d n = target;
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector2d residual = distort(n) - target;
    if (residual.squaredNorm() < 1e-26) break;
    n -= distortJacobian(n).lu().solve(residual);
  }
  return n;
}

Eigen::Vector2d LensModel::project(const Eigen::Vector3d& p) const {
  return normalisedToPixel({p.x() / p.z(), p.y() / p.z()});
}

std::vector<std::string> LensModel::check(const std::string& name) const {
  std::vector<std::string> problems;
  if (width <= 0 || height <= 0) {
    problems.push_back(name + " size " + std::to_string(width) + "x" + std::to_string(height) +
                       " must be positive");
  }
  const std::array<std::pair<const char*, double>, 5> intrinsics{
      {{"fx", fx}, {"fy", fy}, {"cx", cx}, {"cy", cy}, {"skew", skew}}};
  for (const auto& [key, value] : intrinsics) {
    if (!finite(value)) problems.push_back(name + " matrix " + key + " is not finite");
  }
  if (finite(fx) && fx <= 0.0) problems.push_back(name + " focal length fx " + fmt(fx) + " must be positive");
  if (finite(fy) && fy <= 0.0) problems.push_back(name + " focal length fy " + fmt(fy) + " must be positive");
  static constexpr std::array<const char*, 5> kNames{"k1", "k2", "p1", "p2", "k3"};
  for (std::size_t i = 0; i < distortion.size(); ++i) {
    if (!finite(distortion[i])) {
      problems.push_back(name + " distortion " + kNames[i] + " is not finite");
    }
  }
  // Distortion that folds the image back on itself inside the frame cannot be inverted.
  if (problems.empty() && hasDistortion()) {
    for (const auto& corner : {Eigen::Vector2d(0, 0), Eigen::Vector2d(width - 1, 0),
                               Eigen::Vector2d(0, height - 1), Eigen::Vector2d(width - 1, height - 1)}) {
      const Eigen::Vector2d n = pixelToNormalised(corner);
      if (!n.allFinite() || (normalisedToPixel(n) - corner).norm() > 1e-3 ||
          distortJacobian(n).determinant() <= 0.0) {
        problems.push_back(name + " distortion cannot be inverted at the image corner (" +
                           fmt(corner.x()) + ", " + fmt(corner.y()) + ")");
        break;
      }
    }
  }
  return problems;
}

namespace {

// Fritsch-Carlson slope at knot k of a monotone curve: zero at a local extremum or flat
// stretch, else the weighted harmonic mean of the neighbouring secants (one-sided at the ends),
// so the cubic between knots never overshoots and the curve stays monotone.
double monotoneSlope(const std::vector<double>& x, const std::vector<double>& y, std::size_t k) {
  const std::size_t n = x.size();
  auto secant = [&](std::size_t i) { return (y[i + 1] - y[i]) / (x[i + 1] - x[i]); };
  if (n == 2) return secant(0);
  if (k == 0 || k == n - 1) {
    const std::size_t a = k == 0 ? 0 : n - 2, b = k == 0 ? 1 : n - 3;
    const double h0 = x[a + 1] - x[a], h1 = x[b + 1] - x[b];
    const double d0 = secant(a), d1 = secant(b);
    double d = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
    if (d * d0 <= 0.0) d = 0.0;
    else if (d0 * d1 <= 0.0 && std::fabs(d) > 3.0 * std::fabs(d0)) d = 3.0 * d0;
    return d;
  }
  const double before = secant(k - 1), after = secant(k);
  if (before * after <= 0.0) return 0.0;
  const double h0 = x[k] - x[k - 1], h1 = x[k + 1] - x[k];
  const double w1 = 2.0 * h1 + h0, w2 = h1 + 2.0 * h0;
  return (w1 + w2) / (w1 / before + w2 / after);
}

}  // namespace

double ResponseModel::evaluate(double p) const {
  p = std::clamp(p, 0.0, 1.0);
  if (levels.empty()) return std::pow(p, gamma);
  if (p <= levels.front()) return response.front();
  if (p >= levels.back()) return response.back();
  // Monotone cubic (PCHIP) through the measured points: a gamma curve sampled at 17 levels is
  // followed to about 1e-4, where straight segments would leave 3e-3 (a visible ripple).
  const std::size_t k = std::size_t(std::upper_bound(levels.begin(), levels.end(), p) - levels.begin()) - 1;
  const double h = levels[k + 1] - levels[k];
  const double t = (p - levels[k]) / h;
  const double t2 = t * t, t3 = t2 * t;
  return (2.0 * t3 - 3.0 * t2 + 1.0) * response[k] + (t3 - 2.0 * t2 + t) * h * monotoneSlope(levels, response, k) +
         (-2.0 * t3 + 3.0 * t2) * response[k + 1] + (t3 - t2) * h * monotoneSlope(levels, response, k + 1);
}

double ResponseModel::inverse(double r) const {
  r = std::clamp(r, 0.0, 1.0);
  if (levels.empty()) return gamma == 1.0 ? r : std::pow(r, 1.0 / gamma);
  if (r <= response.front()) return levels.front();
  if (r >= response.back()) return levels.back();
  // The curve rises monotonically: bisection to double precision.
  double lo = levels.front(), hi = levels.back();
  for (int i = 0; i < 60 && hi - lo > 1e-15; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (evaluate(mid) < r) lo = mid;
    else hi = mid;
  }
  return lo;
}

std::vector<std::string> ResponseModel::check() const {
  std::vector<std::string> problems;
  if (!finite(gamma) || gamma <= 0.0 || gamma > 10.0) {
    problems.push_back("response gamma " + fmt(gamma) + " must be in (0, 10]");
  }
  if (levels.size() != response.size()) {
    problems.push_back("response curve has " + std::to_string(levels.size()) + " levels but " +
                       std::to_string(response.size()) + " values");
  } else if (!levels.empty()) {
    if (levels.size() < 2) problems.push_back("response curve needs at least 2 levels");
    for (std::size_t i = 0; i < levels.size(); ++i) {
      if (!finite(levels[i]) || !finite(response[i]) || levels[i] < 0.0 || levels[i] > 1.0) {
        problems.push_back("response curve point " + std::to_string(i) + " is not finite or outside [0, 1]");
        break;
      }
      if (i > 0 && (levels[i] <= levels[i - 1] || response[i] < response[i - 1])) {
        problems.push_back("response curve must increase (point " + std::to_string(i) + ")");
        break;
      }
    }
  }
  return problems;
}

std::vector<std::string> RigCalibration::check() const {
  std::vector<std::string> problems = camera.check("camera");
  for (auto& p : projector.check("projector")) problems.push_back(std::move(p));
  if (!R.allFinite()) {
    problems.push_back("R has a value that is not finite");
  } else {
    const double orthogonality = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (orthogonality > 1e-6) {
      problems.push_back("R is not orthonormal (|R^T R - I| = " + fmt(orthogonality) + ")");
    } else if (R.determinant() < 0.0) {
      problems.push_back("R is a reflection (determinant -1), not a rotation");
    }
  }
  if (!T.allFinite()) {
    problems.push_back("T has a value that is not finite");
  } else if (T.norm() < 1e-9) {
    problems.push_back("T is zero: the projector and camera centres coincide, so nothing can be triangulated");
  }
  for (auto& p : response.check()) problems.push_back(std::move(p));
  return problems;
}

std::vector<std::string> RigCalibration::checkImageSize(int width, int height) const {
  std::vector<std::string> problems = check();
  if (camera.width != width || camera.height != height) {
    problems.push_back("calibration is for a " + std::to_string(camera.width) + "x" +
                       std::to_string(camera.height) + " camera but the images are " +
                       std::to_string(width) + "x" + std::to_string(height));
  }
  return problems;
}

RigCalibration defaultVirtualRig() {
  RigCalibration rig;
  rig.camera.width = 1280;
  rig.camera.height = 1024;
  rig.camera.fx = rig.camera.fy = 1600.0;  // about 44 degrees across
  rig.camera.cx = 639.5;
  rig.camera.cy = 511.5;
  rig.camera.distortion = {-0.08, 0.05, 0.0005, -0.0003, 0.0};
  rig.projector.width = 1280;
  rig.projector.height = 800;
  rig.projector.fx = rig.projector.fy = 1500.0;
  rig.projector.cx = 639.5;
  rig.projector.cy = 399.5;
  rig.projector.distortion = {0.02, -0.01, 0.0, 0.0, 0.0};
  // Projector 200 mm to the camera's right (+x), 20 mm lower, toed in by atan(200/1000).
  const double toe_in = std::atan2(200.0, 1000.0);
  const Eigen::Vector3d centre(200.0, 20.0, 0.0);  // projector centre in the camera frame
  // The projector turns towards the camera axis: x_proj of a point on that axis at 1 m is 0.
  rig.R = Eigen::AngleAxisd(toe_in, Eigen::Vector3d::UnitY()).toRotationMatrix();
  rig.T = -rig.R * centre;
  return rig;
}

RigCalibration defaultVirtualRig(int camera_width, int camera_height) {
  RigCalibration rig = defaultVirtualRig();
  const double f = rig.camera.fx * double(camera_width) / double(rig.camera.width);
  rig.camera.width = camera_width;
  rig.camera.height = camera_height;
  rig.camera.fx = rig.camera.fy = f;
  rig.camera.cx = 0.5 * (camera_width - 1);
  rig.camera.cy = 0.5 * (camera_height - 1);
  return rig;
}

}  // namespace fringe::decode
