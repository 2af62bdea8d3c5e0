// Response measurement and the phase-error table; see response.h.
#include "fringe/decode/response.h"

#include <algorithm>
#include <cmath>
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

// Golden-section search on log(gamma) over [0.1, 10]; the cost is unimodal there for any
// increasing curve.
double fitGamma(const ResponseModel& curve) {
  if (curve.levels.size() < 3) return 1.0;
  const double phi = (std::sqrt(5.0) - 1.0) / 2.0;
  double a = std::log(0.1), b = std::log(10.0);
  double c = b - phi * (b - a), d = a + phi * (b - a);
  double fc = gammaCost(curve, std::exp(c)), fd = gammaCost(curve, std::exp(d));
  for (int i = 0; i < 80; ++i) {
    if (fc < fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - phi * (b - a);
      fc = gammaCost(curve, std::exp(c));
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + phi * (b - a);
      fd = gammaCost(curve, std::exp(d));
    }
  }
  return std::exp(0.5 * (a + b));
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

Result<PhaseCorrection> PhaseCorrection::build(const ResponseModel& response,
                                               const ResponseModel& precompensation) {
  for (const ResponseModel* m : {&response, &precompensation}) {
    if (const auto problems = m->check(); !problems.empty())
      return invalidArgument(joinProblems(problems));
  }
  PhaseCorrection table;
  table.delta_.assign(kBins + 1, 0.0f);
  if (response.isLinear() && precompensation.isLinear()) return table;

  // Measured phase along one fringe, continuous, with its true phase -theta.
  constexpr int kSamples = 16384;
  std::vector<double> measured(kSamples + 1), truth(kSamples + 1);
  for (int j = 0; j < kSamples; ++j) {
    const double u = double(j) / kSamples;  // period 1
    double intensity[3];
    for (int k = 0; k < 3; ++k)
      intensity[k] = response.evaluate(sinusoidValue(u, 1.0, k, precompensation));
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
    truth[std::size_t(j)] = -2.0 * kPi * u;
    if (j > 0 && !(measured[std::size_t(j)] < measured[std::size_t(j) - 1])) {
      return badInput(
          "the projector response is too non-linear for phase correction (the phase folds back); "
          "pre-compensate the patterns");
    }
  }
  measured[kSamples] = measured[0] - 2.0 * kPi;
  truth[kSamples] = -2.0 * kPi;
  if (std::fabs(measured[kSamples - 1] - measured[kSamples]) > 0.5) {
    return badInput(
        "the projector response is too non-linear for phase correction; pre-compensate the "
        "patterns");
  }
  for (int b = 0; b <= kBins; ++b) {
    const double phi = -kPi + 2.0 * kPi * b / kBins;
    // Into (measured[end], measured[0]].
    double t = phi - 2.0 * kPi * std::ceil((phi - measured[0]) / (2.0 * kPi));
    // measured falls: find j with measured[j] >= t > measured[j + 1].
    const auto it = std::upper_bound(measured.begin(), measured.end(), t, std::greater<double>());
    const std::size_t j1 =
        std::size_t(std::clamp<std::ptrdiff_t>(it - measured.begin(), 1, kSamples));
    const std::size_t j0 = j1 - 1;
    const double f = (measured[j0] - t) / (measured[j0] - measured[j1]);
    const double true_phase = truth[j0] + f * (truth[j1] - truth[j0]);
    const double delta = wrapToPi(true_phase - t);
    table.delta_[std::size_t(b)] = float(delta);
    table.max_error_ = std::max(table.max_error_, std::fabs(delta));
  }
  return table;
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
