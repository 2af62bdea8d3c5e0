// Camera and projector models of a calibrated structured-light rig.
//
// Both devices are pinholes with Brown-Conrady distortion, the seed's (Bouguet's) model:
//   x_n = (X/Z, Y/Z),  r^2 = |x_n|^2
//   x_d = (1 + k1 r^2 + k2 r^4 + k3 r^6) x_n + (2 p1 x y + p2 (r^2 + 2x^2), p1 (r^2 + 2y^2) + 2 p2 x y)
//   pixel = (fx x_d + skew y_d + cx, fy y_d + cy)
// with distortion stored as (k1, k2, p1, p2, k3), the seed's kc vector and OpenCV's order.
// Pixel centres are at integer coordinates (OpenCV's convention). The projector is an inverse
// camera: its "pixel" is the pattern image pixel that lights a point. Poses: a point X_cam in
// the camera frame is X_proj = R X_cam + T in the projector frame, millimetres.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

namespace fringe::decode {

struct LensModel {
  int width = 0;   // image size, pixels
  int height = 0;
  double fx = 0.0, fy = 0.0;  // focal lengths, pixels
  double cx = 0.0, cy = 0.0;  // principal point, pixels
  double skew = 0.0;          // fx * alpha_c in the seed's notation; 0 for square pixels
  std::array<double, 5> distortion{};  // k1 k2 p1 p2 k3

  bool hasDistortion() const;
  // Normalised undistorted coordinates -> distorted normalised coordinates.
  Eigen::Vector2d distort(const Eigen::Vector2d& normalised) const;
  // Jacobian of distort() at `normalised`.
  Eigen::Matrix2d distortJacobian(const Eigen::Vector2d& normalised) const;
  Eigen::Vector2d normalisedToPixel(const Eigen::Vector2d& normalised) const;  // applies distortion
  // Pixel -> undistorted normalised coordinates, by Gauss-Newton on distort() (converges to
  // 1e-12 within the image for any physically sensible distortion).
  Eigen::Vector2d pixelToNormalised(const Eigen::Vector2d& pixel) const;
  // Projects a point in this device's frame (Z > 0) to a pixel.
  Eigen::Vector2d project(const Eigen::Vector3d& point) const;

  // Problems with this model, each naming `name` ("camera", "projector").
  std::vector<std::string> check(const std::string& name) const;
};

// How the projector-camera response turns a pattern value p in [0, 1] into camera signal:
// signal ~ offset + gain * p^gamma, optionally as a measured curve. Offset and gain are per
// pixel (ambient light, albedo) and do not matter to phase; the shape does.
struct ResponseModel {
  double gamma = 1.0;                // fitted exponent; 1 = linear
  std::vector<double> levels;        // measured curve, if any: pattern values in [0, 1] ...
  std::vector<double> response;      // ... and the normalised response there (0 at 0, 1 at 1)
  bool isLinear() const { return levels.empty() && gamma == 1.0; }
  // Normalised response at pattern value p: the curve when measured (a monotone cubic through
  // its points), else p^gamma.
  double evaluate(double p) const;
  // The pattern value whose response is r (r clamped to [0, 1]); on a flat stretch of the
  // curve, its lowest pattern value. evaluate(inverse(r)) == r for r in the curve's range.
  double inverse(double r) const;
  std::vector<std::string> check() const;
};

struct RigCalibration {
  LensModel camera;
  LensModel projector;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // camera frame -> projector frame
  Eigen::Vector3d T = Eigen::Vector3d::Zero();      // millimetres
  ResponseModel response;

  // Every problem at once: finite values, positive focal lengths, positive sizes, orthonormal
  // R with determinant +1, a non-zero baseline, a usable response.
  std::vector<std::string> check() const;
  // check() plus the camera size against an image actually decoded.
  std::vector<std::string> checkImageSize(int width, int height) const;

  // Projector centre in the camera frame: -R^T T.
  Eigen::Vector3d projectorCentre() const { return -R.transpose() * T; }
};

// The rig the virtual camera uses when none is given: a 1280x1024 camera and a 1280x800
// projector 200 mm to its right, toed in to meet at about 1 m, both mildly distorted.
RigCalibration defaultVirtualRig();
// The same rig with its camera resized (same horizontal field of view, centred principal point).
RigCalibration defaultVirtualRig(int camera_width, int camera_height);

}  // namespace fringe::decode
