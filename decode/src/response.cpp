// Response measurement and the phase-error table; see response.h.
#include "fringe/decode/response.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <string>

#include "fringe/decode/pattern_set.h"

namespace fringe::decode {
namespace {

constexpr double kPi = std::numbers::pi;

double wrapToPi(double a) {
  a = std::remainder(a, 2.0 * kPi);
  return a;
}

Status checkLevels(const std::vector<double>& levels, std::size_t frame_count) {
  if (levels.size() < 2)
    return invalidArgument("a response measurement needs at least two levels (black and white)");
  if (levels.size() != frame_count) {
    return invalidArgument(std::to_string(levels.size()) + " response levels but " +
                           std::to_string(frame_count) + " captures");
  }
  if (std::fabs(levels.front()) > 1e-9 || std::fabs(levels.back() - 1.0) > 1e-9) {
    return invalidArgument("response levels must run from 0 (black) to 1 (white)");
  }
  for (std::size_t i = 1; i < levels.size(); ++i) {
    if (!(levels[i] > levels[i - 1])) return invalidArgument("response levels must increase");
  }
  return Status::ok();
}

// Sum of squared differences between the curve and p^gamma at the interior levels.
double gammaCost(const ResponseModel& curve, double gamma) {
  double cost = 0.0;
  for (std::size_t i = 1; i + 1 < curve.levels.size(); ++i) {
    const double e = curve.response[i] - std::pow(curve.levels[i], gamma);
    cost += e * e;
  }
  return cost;
}

// The middle of the bracket a golden-section search narrows [a, b] to around a minimum of
// `cost` (unimodal there) in `iterations` steps.
template <typename Cost>
double goldenSectionMinimum(Cost&& cost, double a, double b, int iterations) {
  const double phi = (std::sqrt(5.0) - 1.0) / 2.0;
  double c = b - phi * (b - a), d = a + phi * (b - a);
  double fc = cost(c), fd = cost(d);
  for (int i = 0; i < iterations; ++i) {
    if (fc < fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - phi * (b - a);
      fc = cost(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + phi * (b - a);
      fd = cost(d);
    }
  }
  return 0.5 * (a + b);
}

// On log(gamma) over [0.1, 10]; the cost is unimodal there for any increasing curve.
double fitGamma(const ResponseModel& curve) {
  if (curve.levels.size() < 3) return 1.0;
  return std::exp(goldenSectionMinimum([&](double g) { return gammaCost(curve, std::exp(g)); }, std::log(0.1),
                                       std::log(10.0), 80));
}

template <typename T>
Result<ResponseFit> fit(const std::vector<double>& levels,
                        const std::vector<ImageView<const T>>& frames, double to_8bit,
                        double saturation, const ResponseFitOptions& options) {
  if (const auto problems = options.check(); !problems.empty())
    return invalidArgument(joinProblems(problems));
  FRINGE_RETURN_IF_ERROR(checkLevels(levels, frames.size()));
  const int w = frames.front().width(), h = frames.front().height();
  if (w <= 0 || h <= 0) return badInput("the response captures are empty");
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (frames[i].width() != w || frames[i].height() != h) {
      return badInput("response capture " + std::to_string(i + 1) + " is " +
                      std::to_string(frames[i].width()) + "x" + std::to_string(frames[i].height()) +
                      " but the first is " + std::to_string(w) + "x" + std::to_string(h));
    }
  }
  const std::size_t n = levels.size();
  std::vector<std::vector<float>> normalised(n);
  const ImageView<const T>& black = frames.front();
  const ImageView<const T>& white = frames.back();
  uint64_t saturated = 0;
  for (int y = 0; y < h; y += options.stride) {
    for (int x = 0; x < w; x += options.stride) {
      const double i0 = black.at(x, y), i1 = white.at(x, y);
      if (i1 >= saturation) {
        ++saturated;
        continue;
      }
      const double contrast = i1 - i0;
      if (contrast * to_8bit < options.min_contrast) continue;
      for (std::size_t k = 1; k + 1 < n; ++k)
        normalised[k].push_back(float((double(frames[k].at(x, y)) - i0) / contrast));
    }
  }
  const uint64_t pixels =
      n > 2 ? normalised[1].size() : uint64_t(w / options.stride) * uint64_t(h / options.stride);
  if (pixels == 0) {
    return badInput(saturated > 0
                        ? "every bright pixel of the white capture is saturated; lower the exposure"
                        : "no pixel brightens by " + std::to_string(int(options.min_contrast)) +
                              " grey levels from the black to the white capture; is the scene lit "
                              "by the projector?");
  }
  ResponseFit out;
  out.pixels = pixels;
  ResponseModel& m = out.model;
  m.levels = levels;
  m.response.assign(n, 0.0);
  m.response.back() = 1.0;
  for (std::size_t k = 1; k + 1 < n; ++k) {
    // Interquartile mean: robust to pixels the model does not fit (specular, moving), and
    // unlike the median not pulled towards the camera's integer codes where the signal is a
    // fraction of a grey level (the noise dithers them; only a mean averages that out).
    std::vector<float>& v = normalised[k];
    const auto q1 = v.begin() + std::ptrdiff_t(v.size() / 4);
    const auto q3 = v.begin() + std::ptrdiff_t(v.size() - v.size() / 4);
    std::nth_element(v.begin(), q1, v.end());
    std::nth_element(q1, q3 - 1, v.end());
    double sum = 0.0;
    for (auto it = q1; it != q3; ++it) sum += double(*it);
    const double mean = sum / double(q3 - q1);
    // The curve must rise: noise at nearly equal levels must not make it fall.
    m.response[k] = std::clamp(mean, m.response[k - 1], 1.0);
  }
  m.gamma = fitGamma(m);
  out.gamma_rms = n > 2 ? std::sqrt(gammaCost(m, m.gamma) / double(n - 2)) : 0.0;
  return out;
}

}  // namespace

std::vector<std::string> ResponseFitOptions::check() const {
  std::vector<std::string> problems;
  if (!(min_contrast >= 0.5 && min_contrast <= 254.0))
    problems.push_back("minimum contrast must be 0.5..254 grey levels");
  if (stride < 1 || stride > 64) problems.push_back("pixel stride must be 1..64");
  return problems;
}

Result<ResponseFit> fitResponse(const std::vector<double>& levels,
                                const std::vector<ImageView<const uint8_t>>& frames,
                                const ResponseFitOptions& options) {
  if (frames.empty()) return invalidArgument("no response captures");
  return fit(levels, frames, 1.0, 255.0, options);
}

Result<ResponseFit> fitResponse(const std::vector<double>& levels,
                                const std::vector<ImageView<const uint16_t>>& frames, int bit_depth,
                                const ResponseFitOptions& options) {
  if (frames.empty()) return invalidArgument("no response captures");
  if (bit_depth < 9 || bit_depth > 16)
    return invalidArgument("16-bit captures must hold 9..16 significant bits");
  const double top_code = double(((1u << bit_depth) - 1u) << (16 - bit_depth));
  return fit(levels, frames, 255.0 / 65535.0, top_code, options);
}

std::vector<double> responseLevels(int count) {
  std::vector<double> levels;
  count = std::max(count, 2);
  for (int k = 0; k < count; ++k) levels.push_back(std::round(255.0 * k / (count - 1)) / 255.0);
  return levels;
}

namespace {

// The three steps' intensities along one fringe (period 1) through the chain: the patterns'
// pre-compensation, then the device's response, then the attenuation of the harmonics. With no
// attenuation, evaluated directly; with it, from each step's Fourier series (64 harmonics: a
// gamma curve's fall as n^-5 and a measured curve's, a C1 cubic, as n^-3, so the rest is below
// 1e-5 of the fringe), the constant term left out (the phase formula cancels it).
class StepProfiles {
 public:
  // `attenuated`: evaluate through the Fourier series (setBlur), else directly.
  StepProfiles(const ResponseModel& response, const ResponseModel& precompensation, bool attenuated)
      : response_(response), precompensation_(precompensation) {
    if (!attenuated) return;
    constexpr int kSamples = 2048;
    std::vector<std::complex<double>> twiddle(kSamples);
    for (int m = 0; m < kSamples; ++m) twiddle[std::size_t(m)] = std::polar(1.0, -2.0 * kPi * m / kSamples);
    std::vector<double> profile(kSamples);
    for (int k = 0; k < 3; ++k) {
      for (int m = 0; m < kSamples; ++m)
        profile[std::size_t(m)] = response.evaluate(sinusoidValue(double(m) / kSamples, 1.0, k, precompensation));
      for (int n = 1; n <= kMaxHarmonics; ++n) {
        std::complex<double> sum = 0.0;
        for (int m = 0; m < kSamples; ++m) sum += profile[std::size_t(m)] * twiddle[std::size_t((n * m) % kSamples)];
        series_[std::size_t(k)][std::size_t(n)] = 2.0 * sum / double(kSamples);
      }
    }
    setBlur(0.0);
  }

  // Harmonic n scaled by exp(-2 pi^2 s^2 (n^2 - 1)); those scaled below 1e-9 left out.
  void setBlur(double blur_periods) {
    harmonics_ = 0;
    for (int n = 1; n <= kMaxHarmonics; ++n) {
      const double gain = std::exp(-2.0 * kPi * kPi * blur_periods * blur_periods * (double(n) * n - 1.0));
      if (gain < 1e-9) break;
      for (int k = 0; k < 3; ++k)
        coefficients_[std::size_t(k)][std::size_t(n)] = gain * series_[std::size_t(k)][std::size_t(n)];
      harmonics_ = n;
    }
  }

  void intensities(double u, double out[3]) const {
    if (harmonics_ < 0) {
      for (int k = 0; k < 3; ++k) out[k] = response_.evaluate(sinusoidValue(u, 1.0, k, precompensation_));
      return;
    }
    const std::complex<double> z = std::polar(1.0, 2.0 * kPi * u);
    for (int k = 0; k < 3; ++k) {
      std::complex<double> power = z, sum = 0.0;
      for (int n = 1; n <= harmonics_; ++n) {
        sum += coefficients_[std::size_t(k)][std::size_t(n)] * power;
        power *= z;
      }
      out[k] = sum.real();
    }
  }

 private:
  static constexpr int kMaxHarmonics = 64;
  const ResponseModel& response_;
  const ResponseModel& precompensation_;
  int harmonics_ = -1;  // -1: no attenuation, direct evaluation
  std::array<std::array<std::complex<double>, kMaxHarmonics + 1>, 3> series_{}, coefficients_{};
};

// The measured phase at u = j / samples, j = 0..samples (the last one fringe on from the
// first), continuous: it falls with u as the true phase -2 pi u does. Fails where the chain
// folds the phase back (no table can undo that).
Status measuredPhase(const StepProfiles& profiles, int samples, std::vector<double>& measured) {
  measured.resize(std::size_t(samples) + 1);
  for (int j = 0; j < samples; ++j) {
    double intensity[3];
    profiles.intensities(double(j) / samples, intensity);
    const double d1 = std::sqrt(3.0) * (intensity[0] - intensity[2]);
    const double d2 = 2.0 * intensity[1] - intensity[0] - intensity[2];
    if (d1 == 0.0 && d2 == 0.0) {
      return badInput(
          "the projector response is too non-linear for phase correction (no fringe left); "
          "pre-compensate the patterns");
    }
    const double phi = std::atan2(d1, d2);
    measured[std::size_t(j)] =
        j == 0 ? phi : measured[std::size_t(j) - 1] + wrapToPi(phi - measured[std::size_t(j) - 1]);
    if (j > 0 && !(measured[std::size_t(j)] < measured[std::size_t(j) - 1])) {
      return badInput(
          "the projector response is too non-linear for phase correction (the phase folds back); "
          "pre-compensate the patterns");
    }
  }
  measured[std::size_t(samples)] = measured[0] - 2.0 * kPi;
  if (std::fabs(measured[std::size_t(samples) - 1] - measured[std::size_t(samples)]) > 0.5) {
    return badInput(
        "the projector response is too non-linear for phase correction; pre-compensate the "
        "patterns");
  }
  return Status::ok();
}

// The true phase (-2 pi u, wrapped) of measured phase `phi`, by interpolation in `measured`.
double truePhase(const std::vector<double>& measured, double phi) {
  const std::size_t samples = measured.size() - 1;
  // Into (measured[end], measured[0]].
  const double t = phi - 2.0 * kPi * std::ceil((phi - measured[0]) / (2.0 * kPi));
  // measured falls: find j with measured[j] >= t > measured[j + 1].
  const auto it = std::upper_bound(measured.begin(), measured.end(), t, std::greater<double>());
  const std::size_t j1 = std::size_t(std::clamp<std::ptrdiff_t>(it - measured.begin(), 1, std::ptrdiff_t(samples)));
  const std::size_t j0 = j1 - 1;
  const double f = (measured[j0] - t) / (measured[j0] - measured[j1]);
  return wrapToPi(-2.0 * kPi * (double(j0) + f) / double(samples));
}

Status checkChain(const ResponseModel& response, const ResponseModel& precompensation, double blur_periods) {
  for (const ResponseModel* m : {&response, &precompensation}) {
    if (const auto problems = m->check(); !problems.empty()) return invalidArgument(joinProblems(problems));
  }
  if (!(blur_periods >= 0.0 && blur_periods <= PhaseCorrection::kMaxBlurPeriods))
    return invalidArgument("the harmonic attenuation must be 0.." + std::to_string(PhaseCorrection::kMaxBlurPeriods) +
                           " fringe periods");
  return Status::ok();
}

}  // namespace

Result<PhaseCorrection> PhaseCorrection::build(const ResponseModel& response,
                                               const ResponseModel& precompensation, double blur_periods) {
  FRINGE_RETURN_IF_ERROR(checkChain(response, precompensation, blur_periods));
  PhaseCorrection table;
  table.delta_.assign(kBins + 1, 0.0f);
  if (response.isLinear() && precompensation.isLinear()) return table;

  constexpr int kSamples = 16384;
  std::vector<double> measured;
  StepProfiles profiles(response, precompensation, blur_periods > 0.0);
  if (blur_periods > 0.0) profiles.setBlur(blur_periods);
  FRINGE_RETURN_IF_ERROR(measuredPhase(profiles, kSamples, measured));
  for (int b = 0; b <= kBins; ++b) {
    const double phi = -kPi + 2.0 * kPi * b / kBins;
    const double delta = wrapToPi(truePhase(measured, phi) - phi);
    table.delta_[std::size_t(b)] = float(delta);
    table.max_error_ = std::max(table.max_error_, std::fabs(delta));
  }
  return table;
}

namespace {

// Phase ripple (radians) of a phase distribution given as bin counts at `phases`: a phase error
// a sin(3 theta) gives the distribution a third harmonic of magnitude 3a/2, a sin(6 theta) a
// sixth of 3a; the root sum of squares of the two amplitudes.
double rippleOf(const std::vector<double>& phases, const std::vector<uint64_t>& counts, uint64_t total) {
  std::complex<double> h3 = 0.0, h6 = 0.0;
  for (std::size_t b = 0; b < phases.size(); ++b) {
    if (counts[b] == 0) continue;
    h3 += double(counts[b]) * std::polar(1.0, 3.0 * phases[b]);
    h6 += double(counts[b]) * std::polar(1.0, 6.0 * phases[b]);
  }
  const double a3 = std::abs(h3) / double(total) / 1.5, a6 = std::abs(h6) / double(total) / 3.0;
  return std::sqrt(a3 * a3 + a6 * a6);
}

}  // namespace

Result<ResponseAttenuation> estimateResponseAttenuation(ImageView<const float> wrapped, ImageView<const uint8_t> state,
                                                        const ResponseModel& response,
                                                        const ResponseModel& precompensation) {
  FRINGE_RETURN_IF_ERROR(checkChain(response, precompensation, 0.0));
  if (wrapped.width() != state.width() || wrapped.height() != state.height())
    return invalidArgument("the phase and its state differ in size");
  constexpr int kBinsHistogram = 1024;
  std::vector<uint64_t> counts(kBinsHistogram, 0);
  ResponseAttenuation out;
  for (int y = 0; y < wrapped.height(); ++y) {
    const float* p = wrapped.row(y);
    const uint8_t* s = state.row(y);
    for (int x = 0; x < wrapped.width(); ++x) {
      if (s[x] != 0 || !std::isfinite(p[x])) continue;
      const int b = int((double(p[x]) + kPi) * (kBinsHistogram / (2.0 * kPi)));
      ++counts[std::size_t(std::clamp(b, 0, kBinsHistogram - 1))];
      ++out.pixels;
    }
  }
  if (out.pixels < kAttenuationMinPixels) return out;
  std::vector<double> measured_at(kBinsHistogram), corrected(kBinsHistogram);
  for (int b = 0; b < kBinsHistogram; ++b) measured_at[std::size_t(b)] = -kPi + 2.0 * kPi * (b + 0.5) / kBinsHistogram;
  out.ripple_uncorrected = rippleOf(measured_at, counts, out.pixels);
  if (response.isLinear() && precompensation.isLinear()) {
    out.estimated = true;
    out.ripple_curve_only = out.ripple_corrected = out.ripple_uncorrected;
    return out;
  }
  // The ripple left by the table for attenuation s.
  std::vector<double> measured;
  StepProfiles profiles(response, precompensation, true);
  auto rippleAfter = [&](double s) -> Result<double> {
    profiles.setBlur(s);
    FRINGE_RETURN_IF_ERROR(measuredPhase(profiles, 2048, measured));
    for (int b = 0; b < kBinsHistogram; ++b)
      corrected[std::size_t(b)] = truePhase(measured, measured_at[std::size_t(b)]);
    return rippleOf(corrected, counts, out.pixels);
  };
  auto curve_only = rippleAfter(0.0);
  if (!curve_only) return curve_only.status();
  out.ripple_curve_only = *curve_only;
  // A grid, then golden-section search in the best grid cell's neighbourhood.
  constexpr double kStep = 0.01;
  double best_s = 0.0, best = *curve_only;
  for (double s = kStep; s <= PhaseCorrection::kMaxBlurPeriods + 1e-9; s += kStep) {
    auto r = rippleAfter(s);
    if (!r) continue;  // this much attenuation folds the phase: not the chain measured
    if (*r < best) {
      best = *r;
      best_s = s;
    }
  }
  auto cost = [&](double s) {
    auto r = rippleAfter(s);
    return r ? *r : std::numeric_limits<double>::infinity();
  };
  const double refined = goldenSectionMinimum(cost, std::max(0.0, best_s - kStep),
                                              std::min(PhaseCorrection::kMaxBlurPeriods, best_s + kStep), 14);
  const double refined_ripple = cost(refined);
  if (refined_ripple < best) {
    best = refined_ripple;
    best_s = refined;
  }
  out.estimated = true;
  out.blur_periods = best_s;
  out.ripple_corrected = best;
  return out;
}

float PhaseCorrection::correct(float phase) const {
  const float x = (phase + float(kPi)) * (float(kBins) / float(2.0 * kPi));
  const int i = std::clamp(int(x), 0, kBins - 1);
  const float f = x - float(i);
  float out =
      phase + delta_[std::size_t(i)] + f * (delta_[std::size_t(i) + 1] - delta_[std::size_t(i)]);
  if (out > float(kPi)) out -= float(2.0 * kPi);
  if (out < -float(kPi)) out += float(2.0 * kPi);
  return out;
}

void PhaseCorrection::correct(ImageView<float> phase, ImageView<const uint8_t> state) const {
  if (isIdentity()) return;
  for (int y = 0; y < phase.height(); ++y) {
    float* p = phase.row(y);
    const uint8_t* s = state.row(y);
    for (int x = 0; x < phase.width(); ++x) {
      if (s[x] == 0) p[x] = correct(p[x]);
    }
  }
}

}  // namespace fringe::decode
