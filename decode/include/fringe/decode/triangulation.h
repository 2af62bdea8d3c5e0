// Calibrated triangulation: a camera pixel's ray meets the projector's column (or row) surface.
//
// For vertical fringes the pattern codes the projector column u. The camera ray of pixel
// (x, y), X = t (x_n, y_n, 1), maps into the projector's normalised undistorted plane along a
// straight epipolar line y' = alpha + beta x'; the point on it whose *distorted* projector
// pixel column is u is found by Newton's method (exact projector distortion, converged to
// 1e-6 px), and t follows in closed form. Rows (horizontal fringes) are the same with the axes
// swapped. Per-pixel ray and epipolar coefficients are computed once per calibration.
#pragma once

#include <cstdint>

#include "fringe/core/image.h"
#include "fringe/core/result.h"
#include "fringe/decode/calibration.h"
#include "fringe/decode/types.h"

namespace fringe::decode {

class Triangulator {
 public:
  // Precomputes per-pixel geometry. Fails when R, T leave the coded axis (nearly) parallel
  // to the epipolar lines, where depth cannot be resolved from that axis.
  Status prepare(const RigCalibration& rig, FringeOrientation coded_axis);
  bool prepared() const { return width_ > 0; }
  const RigCalibration& rig() const { return rig_; }
  FringeOrientation codedAxis() const { return axis_; }

  // Depth Z (mm, camera frame) of pixel (x, y) lit by projector coordinate `coordinate`
  // (column for vertical fringes, row for horizontal), or NaN when the ray and the projector
  // surface do not meet in front of both devices.
  float depthAt(int x, int y, float coordinate) const;
  // The projector coordinate that lights pixel (x, y)'s ray at depth z (exact, distorted).
  double coordinateAtDepth(int x, int y, double z) const;
  // Both projector coordinates (column, row) of that point.
  Eigen::Vector2d projectorPixelAtDepth(int x, int y, double z) const;
  // Undistorted normalised camera ray (x_n, y_n) of a pixel: the point is Z * (x_n, y_n, 1).
  float rayX(int x, int y) const { return geometry_.row(y)[kFields * x + 0]; }
  float rayY(int x, int y) const { return geometry_.row(y)[kFields * x + 1]; }

  // Whole images: depth and camera-frame X, Y where `coordinate` is finite, NaN elsewhere.
  void triangulate(ImageView<const float> coordinate, ImageView<float> depth,
                   ImageView<float> x_mm, ImageView<float> y_mm) const;

 private:
  static constexpr int kFields = 6;  // x_n, y_n, a (R d along the coded axis), b (R d).z, alpha, beta
  RigCalibration rig_;
  FringeOrientation axis_ = FringeOrientation::kVertical;
  int width_ = 0, height_ = 0;
  bool exact_projector_ = false;  // projector distortion or skew: Newton along the line
  Image<float> geometry_;
};

// Two rays meeting: the midpoint of the shortest segment between the camera ray of `pixel`
// and the projector ray of projector pixel (u, v), for codes that give both coordinates.
// Returns the point in the camera frame (mm); NaN components when the rays are parallel.
Eigen::Vector3d triangulateRayRay(const RigCalibration& rig, const Eigen::Vector2d& camera_pixel,
                                  const Eigen::Vector2d& projector_pixel);

}  // namespace fringe::decode
