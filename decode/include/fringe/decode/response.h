// The projector-camera response, and what it does to three-phase decoding.
//
// Measuring it: the projector shows uniform levels p_0 = 0 < ... < p_n = 1 and the camera
// captures each. At a pixel, I(p) = A + B r(p) with A (ambient, projector black) and B
// (albedo, irradiance) unknown, so (I(p) - I(0)) / (I(1) - I(0)) = r(p): the normalised
// response, the same at every pixel for a linear camera. fitResponse() takes its interquartile
// mean over the pixels with enough contrast, per level, and fits r(p) = p^gamma to it.
//
// Its effect: three-phase frames I_k = A + B r(s_k(theta)) of a non-linear r decode to a phase
// phi(theta) != -theta (the "wavy plane" of uncorrected scanners, at three times the fringe
// frequency). A and B cancel in the phase formula, so the error depends on theta alone, and a
// table indexed by the measured phase undoes it exactly (PhaseCorrection). Pre-compensating
// the patterns (PatternSetSpec::precompensation) is the other cure; the table then models what
// is left (nothing when the two responses agree).
//
// What reaches the camera is not the projector's curve alone: its pixel grid, defocus and the
// camera's blur low-pass the fringe, and the harmonics the curve adds (the ones that alias onto
// the fundamental in three-step decoding: 2, 4, 5, 7, ...) lose more of their amplitude than
// the fundamental does, the more so the shorter the period. A table built from the curve alone
// then over-corrects (at a 20 px period behind 1.5 px of blur it leaves half the ripple). The
// table takes that attenuation as a Gaussian of sigma s fringe periods (harmonic n keeps
// exp(-2 pi^2 s^2 (n^2 - 1)) of its amplitude relative to the fundamental), and
// estimateResponseAttenuation() measures s from the captures themselves: over a scene that
// spans many fringes the true phase is uniformly distributed, so the distribution of the
// measured phase shows the phase error (its density ripples at three and six times the fringe
// frequency) and the right s is the one whose table leaves the corrected phase uniform.
#pragma once

#include <cstdint>
#include <vector>

#include "fringe/core/image.h"
#include "fringe/core/result.h"
#include "fringe/decode/calibration.h"

namespace fringe::decode {

struct ResponseFitOptions {
  double min_contrast = 20.0;  // I(1) - I(0) a pixel needs, 8-bit grey levels
  int stride = 2;              // use every stride-th pixel each way (the mean needs no more)
  std::vector<std::string> check() const;
};

struct ResponseFit {
  ResponseModel model;     // the measured curve (levels, response) and the fitted gamma
  double gamma_rms = 0.0;  // rms of curve - p^gamma over the levels
  uint64_t pixels = 0;     // pixels the curve was measured on
};

// `levels`: pattern values, strictly increasing from 0 to 1; `frames[i]` the capture of
// levels[i], all the same size. 16-bit frames hold `bit_depth` significant bits, MSB-aligned.
Result<ResponseFit> fitResponse(const std::vector<double>& levels,
                                const std::vector<ImageView<const uint8_t>>& frames,
                                const ResponseFitOptions& options = {});
Result<ResponseFit> fitResponse(const std::vector<double>& levels,
                                const std::vector<ImageView<const uint16_t>>& frames, int bit_depth,
                                const ResponseFitOptions& options = {});

// Uniform levels for a response measurement: n values k / (n - 1), rounded to 8-bit codes so
// an 8-bit pattern shows them exactly.
std::vector<double> responseLevels(int count);

// Measured wrapped phase -> the phase a linear response would have given.
class PhaseCorrection {
 public:
  // The projector shows sinusoids pre-compensated for `precompensation` through a device of
  // response `response`. Fails when the chain is so non-linear that the measured phase is not
  // monotonic in the true one (no table can undo that; pre-compensate the patterns instead).
  // `blur_periods`: the harmonics' attenuation, Gaussian sigma in fringe periods (0: none, the
  // curve alone; at most kMaxBlurPeriods).
  static constexpr double kMaxBlurPeriods = 0.3;
  static Result<PhaseCorrection> build(const ResponseModel& response,
                                       const ResponseModel& precompensation, double blur_periods = 0.0);

  bool isIdentity() const { return max_error_ < 1e-6; }
  double maxError() const { return max_error_; }  // largest phase error corrected, radians

  float correct(float phase) const;
  // Corrects `phase` in place where state == 0 (pixels that have fringes).
  void correct(ImageView<float> phase, ImageView<const uint8_t> state) const;

 private:
  static constexpr int kBins = 4096;
  std::vector<float> delta_;  // kBins + 1 corrections over measured phase [-pi, pi]
  double max_error_ = 0.0;
};

// The attenuation of the fringe's harmonics, measured on one decode's wrapped phase.
struct ResponseAttenuation {
  bool estimated = false;      // false: too few fringe pixels to measure (blur_periods stays 0)
  double blur_periods = 0.0;   // Gaussian sigma of the attenuation, fringe periods
  uint64_t pixels = 0;         // fringe pixels (state 0) the phase distribution was taken over
  // Phase ripple left, radians (amplitude of the error at 3x and 6x the fringe frequency, from
  // the phase distribution's harmonics): uncorrected, after the curve-only table (what a
  // table that ignores the attenuation leaves), and after the table with blur_periods.
  double ripple_uncorrected = 0.0;
  double ripple_curve_only = 0.0;
  double ripple_corrected = 0.0;
};

// Measures blur_periods from `wrapped` (uncorrected phase of a scene spanning many fringes,
// radians, where state == 0) for the chain `response` through patterns pre-compensated for
// `precompensation`: the s in [0, PhaseCorrection::kMaxBlurPeriods] whose table leaves the
// flattest phase distribution. Needs kAttenuationMinPixels fringe pixels; fewer give estimated = false.
inline constexpr uint64_t kAttenuationMinPixels = 20000;
Result<ResponseAttenuation> estimateResponseAttenuation(ImageView<const float> wrapped, ImageView<const uint8_t> state,
                                                        const ResponseModel& response,
                                                        const ResponseModel& precompensation);

}  // namespace fringe::decode
