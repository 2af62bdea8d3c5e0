// Where the board's points fall in the projector, by the two methods of the literature.
//
// Local homographies (Moreno & Taubin 2012): the projector shows Gray-code + phase sets along
// columns and rows, which decode to an absolute projector column and row per camera pixel
// (decode::MetricDecoder, coordinates only). Around each printed corner the camera->projector
// map is a homography (the board is flat; the lenses are smooth over a small window), fitted by
// least squares to the decoded pixels in a window (misread ones dropped) and applied to the corner:
// the corner in projector pixels, sub-pixel, without knowing the camera's calibration. The fit's
// residual says how clean the coordinates are: a projector gamma the phase was not corrected for
// makes them wave at three times the fringe frequency, which the residual's harmonic content shows.
//
// Inverse camera (the seed's method, Lanman & Taubin): the printed corners give the board's
// plane through the calibrated camera; the projector shows a checkerboard of known pixel corners
// on the board's blank strip; the camera finds those corners, and their rays meet the plane in
// board points. Each view then has board points and their projector pixels, as for a camera.
// Its accuracy rests on the camera calibration (errors there move the plane).
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "fringe/calibrate/board.h"
#include "fringe/core/image.h"
#include "fringe/core/result.h"
#include "fringe/decode/calibration.h"
#include "fringe/calibrate/lens_calibration.h"

namespace fringe::calibrate {

struct LocalHomographyOptions {
  int half_window = 24;     // pixels each side of the corner (Moreno & Taubin: 47 x 47)
  int min_pixels = 40;      // decoded pixels a window needs
  double outlier_px = 1.0;  // a decoded pixel this far from the window's homography is dropped
  std::vector<std::string> check() const;
};

struct ProjectorCornerStats {
  int corners = 0, dropped = 0;  // corners mapped, and those whose window had too few pixels
  double residual_rms_px = 0;    // decoded coordinates about the fitted homographies (inliers)
  int pixels = 0, outliers = 0;  // decoded pixels in the windows, and those dropped
  // Amplitude of the residual's component at three times the fringe frequency, pixels: the
  // signature of an uncorrected projector response (gamma); noise leaves it near 0.
  double wave_px = 0;
};

// `u` and `v`: absolute projector column and row per camera pixel, NaN where not decoded;
// `period` the fringe period they were decoded from (for the wave measure).
Result<StereoView> projectorCornersByHomography(const std::string& name,
                                                const BoardDetection& board,
                                                ImageView<const float> u, ImageView<const float> v,
                                                double period,
                                                const LocalHomographyOptions& options,
                                                ProjectorCornerStats* stats);

// `printed`: the printed board's corners; `projected`: the projected checker's corners in the
// camera image, in the order of `checker.corners()`.
Result<StereoView> projectorCornersByInverseCamera(const std::string& name,
                                                   const BoardDetection& printed,
                                                   const std::vector<cv::Point2f>& projected,
                                                   const ProjectedChecker& checker,
                                                   const decode::LensModel& camera);

// Share of the board's pixels at or above `level` (8-bit): over-exposure under the projector.
double saturatedShare(ImageView<const uint8_t> image, const std::vector<cv::Point2f>& corners,
                      int level = 250);

}  // namespace fringe::calibrate
