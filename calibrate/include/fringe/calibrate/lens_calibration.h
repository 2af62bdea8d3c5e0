// Fitting lenses and the projector-camera pose to board correspondences, and the diagnostics
// a user can act on: what is wrong with the views before a fit, and what the fit says after.
//
// The camera and the projector are fitted alike (the projector is an inverse camera: its
// "image" points are the pattern pixels that light each board corner). cv::calibrateCamera
// fits fx, fy, cx, cy and k1 k2 p1 p2 (k3 on request: it is poorly constrained unless the views
// reach the image corners, and a free k3 then wanders); skew is zero. The pose comes from
// cv::stereoCalibrate with both lenses fixed, then optionally a joint refinement of all of it.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "fringe/core/result.h"
#include "fringe/decode/calibration.h"

namespace fringe::calibrate {

// One view's correspondences: board points (mm, board frame) and where they appear.
struct ViewPoints {
  std::string name;
  std::vector<cv::Point3f> object;
  std::vector<cv::Point2f> image;
};

// Which image cells a set of views' points fall in: the coverage map the user fills.
struct CoverageMap {
  int cols = 8, rows = 6;
  int width = 0, height = 0;
  std::vector<int> counts;  // points per cell, row-major
  CoverageMap() = default;
  CoverageMap(int image_width, int image_height, int map_cols = 8, int map_rows = 6);
  void add(const std::vector<cv::Point2f>& points);
  double fraction() const;  // cells with at least one point
  // One text row per map row: '.' empty, then 1-9, '#' for 10 or more points.
  std::vector<std::string> ascii() const;
};

struct LensFitOptions {
  bool fit_k3 = false;
  bool fit_tangential = true;
  int min_views = 3;           // fewer: refused
  int recommended_views = 10;  // fewer: a warning
  // Board orientations, measured before the fit through a nominal lens (so an uncorrected
  // distortion makes parallel views look up to ~6 degrees apart): less than this apart is
  // refused, and less than the second a warning.
  double min_angle_spread_degrees = 10.0;
  double warn_angle_spread_degrees = 20.0;
  double min_coverage = 0.5;  // fraction of the coverage map's cells
  double outlier_factor =
      3.0;  // a view worse than this many times the median (and 0.5 px) is named
  std::vector<std::string> check() const;
};

struct ViewError {
  std::string name;
  double rms_px = 0;
  int points = 0;
};

struct LensFit {
  decode::LensModel lens;
  double rms_px = 0;  // over every point of every view
  std::vector<ViewError> views;
  std::vector<cv::Mat> rvecs, tvecs;                      // board -> device pose per view
  double fx_std = 0, fy_std = 0, cx_std = 0, cy_std = 0;  // one-sigma uncertainty, pixels
  CoverageMap coverage;
  std::vector<std::string> warnings;  // each one a sentence saying what to do
};

// What the views' geometry allows, before fitting: an error (Status) for the cases no fit can
// recover from (too few views, every view at the same angle), warnings for the rest. `device`
// names the lens in messages ("camera", "projector").
struct PoseDiagnostics {
  double angle_spread_degrees = 0;  // largest angle between two views' board normals
  double tilt_x_spread_degrees = 0,
         tilt_y_spread_degrees = 0;  // spread of the tilts about each image axis
  std::vector<std::string> warnings;
};
Result<PoseDiagnostics> diagnosePoses(const std::string& device,
                                      const std::vector<ViewPoints>& views, int width, int height,
                                      const LensFitOptions& options);

Result<LensFit> fitLens(const std::string& device, const std::vector<ViewPoints>& views, int width,
                        int height, const LensFitOptions& options);

// Per view: the same board points seen by the camera and lit by the projector.
struct StereoView {
  std::string name;
  std::vector<cv::Point3f> object;
  std::vector<cv::Point2f> camera;
  std::vector<cv::Point2f> projector;
};

struct StereoFit {
  decode::RigCalibration rig;  // camera, projector, R, T (response left default)
  double rms_px = 0;           // both devices' points together
  double camera_rms_px = 0, projector_rms_px = 0;
  std::vector<ViewError> camera_views, projector_views;
  std::vector<std::string> warnings;
};

// Pose of the projector from the camera with both lenses given; `refine_all` then lets the
// lenses move too (a joint bundle adjustment of everything).
Result<StereoFit> fitStereo(const std::vector<StereoView>& views, const decode::LensModel& camera,
                            const decode::LensModel& projector, bool refine_all);

// Conversions between decode::LensModel and OpenCV's matrices.
cv::Mat cameraMatrix(const decode::LensModel& lens);
cv::Mat distortionVector(const decode::LensModel& lens);
decode::LensModel lensFrom(const cv::Mat& K, const cv::Mat& distortion, int width, int height);

}  // namespace fringe::calibrate
