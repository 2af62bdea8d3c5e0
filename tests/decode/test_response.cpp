// Projector-camera response: the inverse of the model, the fit from uniform-level captures,
// and the phase-error table against the exact phase of synthetic non-linear fringes.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "fringe/decode/pattern_set.h"
#include "fringe/decode/response.h"

namespace fringe {
namespace {

using decode::PhaseCorrection;
using decode::ResponseModel;
constexpr double kPi = std::numbers::pi;

double wrap(double a) {
  return std::remainder(a, 2.0 * kPi);
}

// Phase the decoder measures at true phase -2 pi u for a pixel with offset a and gain b.
double measuredPhase(double u, const ResponseModel& device, const ResponseModel& precompensation,
                     double a, double b) {
  double i[3];
  for (int k = 0; k < 3; ++k)
    i[k] = a + b * device.evaluate(decode::sinusoidValue(u, 1.0, k, precompensation));
  return std::atan2(std::sqrt(3.0) * (i[0] - i[2]), 2.0 * i[1] - i[0] - i[2]);
}

TEST(Response, InverseUndoesEvaluateForGammaAndCurve) {
  ResponseModel gamma;
  gamma.gamma = 2.2;
  ResponseModel curve;
  curve.levels = {0.0, 0.25, 0.5, 0.75, 1.0};
  curve.response = {0.0, 0.05, 0.2, 0.5, 1.0};
  for (const ResponseModel* m : {&gamma, &curve}) {
    for (double r = 0.0; r <= 1.0; r += 0.01) EXPECT_NEAR(m->evaluate(m->inverse(r)), r, 1e-12);
  }
  EXPECT_NEAR(gamma.inverse(0.5), std::pow(0.5, 1 / 2.2), 1e-12);
}

TEST(PhaseCorrection, LinearChainIsTheIdentity) {
  auto table = PhaseCorrection::build(ResponseModel{}, ResponseModel{});
  ASSERT_TRUE(table.isOk());
  EXPECT_TRUE(table->isIdentity());
  ResponseModel g;
  g.gamma = 2.2;
  auto cancelled = PhaseCorrection::build(g, g);  // patterns pre-compensated for the device
  ASSERT_TRUE(cancelled.isOk());
  EXPECT_TRUE(cancelled->isIdentity()) << cancelled->maxError();
}

TEST(PhaseCorrection, UndoesGammaAtEveryPhaseWhateverTheOffsetAndGain) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> offset(0.0, 40.0), gain(20.0, 200.0);
  for (double device_gamma : {1.6, 2.2, 2.8}) {
    for (double pre_gamma : {1.0, 1.8}) {
      ResponseModel device, pre;
      device.gamma = device_gamma;
      pre.gamma = pre_gamma;
      auto table = PhaseCorrection::build(device, pre);
      ASSERT_TRUE(table.isOk()) << table.status().message();
      double raw = 0, corrected = 0;
      for (int j = 0; j < 2000; ++j) {
        const double u = j / 2000.0;
        const double phi = measuredPhase(u, device, pre, offset(rng), gain(rng));
        raw = std::max(raw, std::fabs(wrap(phi + 2 * kPi * u)));
        corrected = std::max(corrected, std::fabs(wrap(table->correct(float(phi)) + 2 * kPi * u)));
      }
      if (device_gamma != pre_gamma) {
        EXPECT_GT(raw, 0.01) << device_gamma << " " << pre_gamma;
      }
      EXPECT_LT(corrected, 2e-4) << device_gamma << " pre " << pre_gamma << " raw " << raw;
      EXPECT_NEAR(table->maxError(), raw, 2e-3);
    }
  }
}

TEST(PhaseCorrection, RefusesAResponseThatFoldsThePhase) {
  ResponseModel binary;  // a projector that only shows black or white
  binary.levels = {0.0, 0.49, 0.51, 1.0};
  binary.response = {0.0, 0.0, 1.0, 1.0};
  auto table = PhaseCorrection::build(binary, ResponseModel{});
  ASSERT_FALSE(table.isOk());
  EXPECT_NE(table.status().message().find("pre-compensate"), std::string::npos)
      << table.status().message();
}

// The phase of fringes of period `period` px through `device` and a Gaussian blur of `blur_px`
// (sigma), by direct convolution of the emitted profile: independent of the table's Fourier
// model. Sampled at `samples` points of one period; u in periods.
std::vector<double> blurredMeasuredPhase(const ResponseModel& device, double period, double blur_px, int samples) {
  std::vector<double> out(static_cast<std::size_t>(samples));
  const double step = 0.02;  // px
  const int half = int(std::ceil(5.0 * blur_px / step));
  for (int j = 0; j < samples; ++j) {
    const double u = double(j) / samples;
    double i[3] = {0, 0, 0}, weight = 0;
    for (int t = -half; t <= half; ++t) {
      const double dx = t * step;
      const double g = blur_px > 0 ? std::exp(-0.5 * dx * dx / (blur_px * blur_px)) : 1.0;
      for (int k = 0; k < 3; ++k) i[k] += g * device.evaluate(decode::sinusoidValue(u + dx / period, 1.0, k, {}));
      weight += g;
    }
    out[std::size_t(j)] = std::atan2(std::sqrt(3.0) * (i[0] - i[2]), 2.0 * i[1] - i[0] - i[2]);
  }
  return out;
}

TEST(PhaseCorrection, AccountsForTheBlurThatAttenuatesTheHarmonics) {
  // Gamma 2.2 at a 20 px period behind 1.5 px of blur: the curve-only table over-corrects
  // (the harmonics it undoes arrive weakened); the table given the blur undoes the rest.
  ResponseModel device;
  device.gamma = 2.2;
  const double period = 20.0, blur = 1.5;
  auto curve_only = PhaseCorrection::build(device, {});
  auto attenuated = PhaseCorrection::build(device, {}, blur / period);
  ASSERT_TRUE(curve_only.isOk() && attenuated.isOk());
  EXPECT_LT(attenuated->maxError(), 0.8 * curve_only->maxError());
  const std::vector<double> phase = blurredMeasuredPhase(device, period, blur, 400);
  double raw = 0, left_curve_only = 0, left_attenuated = 0;
  for (std::size_t j = 0; j < phase.size(); ++j) {
    const double truth = -2.0 * kPi * double(j) / double(phase.size());
    raw = std::max(raw, std::fabs(wrap(phase[j] - truth)));
    left_curve_only = std::max(left_curve_only, std::fabs(wrap(curve_only->correct(float(phase[j])) - truth)));
    left_attenuated = std::max(left_attenuated, std::fabs(wrap(attenuated->correct(float(phase[j])) - truth)));
  }
  std::printf("gamma 2.2, period 20 px, blur 1.5 px: error %.4f rad raw, %.4f after the curve-only table, %.5f "
              "after the attenuated table\n", raw, left_curve_only, left_attenuated);
  EXPECT_GT(left_curve_only, 0.2 * raw);
  EXPECT_LT(left_attenuated, 0.02 * raw);
  EXPECT_FALSE(PhaseCorrection::build(device, {}, -0.1).isOk());
  EXPECT_FALSE(PhaseCorrection::build(device, {}, PhaseCorrection::kMaxBlurPeriods + 0.01).isOk());
}

// A camera image whose pixels see projector coordinates spread over many fringes (a slanted
// surface), phase measured through `device` and `blur_px` of blur, plus phase noise.
void syntheticPhaseImage(const ResponseModel& device, double period, double blur_px, Image<float>& phase,
                         Image<uint8_t>& state) {
  const std::vector<double> profile = blurredMeasuredPhase(device, period, blur_px, 2000);
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.02);
  phase.reset(400, 300);
  state.reset(400, 300);
  for (int y = 0; y < 300; ++y) {
    for (int x = 0; x < 400; ++x) {
      const double c = 1.37 * x + 0.41 * y + 0.002 * x * x;  // projector column
      double u = c / period;
      u -= std::floor(u);
      const double f = u * 2000.0;
      const std::size_t j0 = std::size_t(f) % 2000, j1 = (j0 + 1) % 2000;
      const double a = profile[j0], b = profile[j0] + wrap(profile[j1] - profile[j0]);
      phase.at(x, y) = float(wrap(a + (f - std::floor(f)) * (b - a) + noise(rng)));
      state.at(x, y) = (x % 97 == 0) ? 1 : 0;  // some pixels without fringes, left out
    }
  }
}

TEST(ResponseAttenuation, MeasuredFromThePhaseDistributionOfTheCapture) {
  ResponseModel device;
  device.gamma = 2.2;
  const double period = 20.0;
  for (double blur : {0.0, 1.5, 2.5}) {
    SCOPED_TRACE(blur);
    Image<float> phase;
    Image<uint8_t> state;
    syntheticPhaseImage(device, period, blur, phase, state);
    auto estimate = decode::estimateResponseAttenuation(phase.cview(), state.cview(), device, {});
    ASSERT_TRUE(estimate.isOk()) << estimate.status().message();
    std::printf("blur %.1f px: measured %.3f px, %llu pixels, ripple %.4f rad uncorrected, %.4f curve-only table, "
                "%.4f measured table\n", blur, estimate->blur_periods * period,
                static_cast<unsigned long long>(estimate->pixels), estimate->ripple_uncorrected,
                estimate->ripple_curve_only, estimate->ripple_corrected);
    EXPECT_TRUE(estimate->estimated);
    EXPECT_EQ(estimate->pixels, 300u * (400u - 5u));
    EXPECT_NEAR(estimate->blur_periods * period, blur, 0.25);
    EXPECT_GT(estimate->ripple_uncorrected, 0.03);
    EXPECT_LT(estimate->ripple_corrected, 0.1 * estimate->ripple_uncorrected);
    if (blur > 0) {
      EXPECT_LT(estimate->ripple_corrected, 0.25 * estimate->ripple_curve_only);
    }
  }
  // Too few fringe pixels to measure: not estimated, no attenuation assumed.
  Image<float> small(100, 100);  // zeroed
  Image<uint8_t> small_state(100, 100);
  auto few = decode::estimateResponseAttenuation(small.cview(), small_state.cview(), device, {});
  ASSERT_TRUE(few.isOk());
  EXPECT_FALSE(few->estimated);
  EXPECT_EQ(few->blur_periods, 0.0);
}

// Captures of uniform levels: offset and gain vary per pixel (ambient, albedo), read noise.
template <typename T>
std::vector<Image<T>> levelCaptures(const std::vector<double>& levels, double gamma,
                                    double full_scale, int w, int h, double noise_dn) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, noise_dn * full_scale / 255.0);
  Image<float> a(w, h), b(w, h);
  std::uniform_real_distribution<double> offset(5.0, 30.0), gain(60.0, 210.0);
  for (std::size_t i = 0; i < a.pixelCount(); ++i) {
    a.data()[i] = float(offset(rng) * full_scale / 255.0);
    b.data()[i] = float(gain(rng) * full_scale / 255.0);
  }
  std::vector<Image<T>> frames;
  for (double p : levels) {
    Image<T> f(w, h);
    for (std::size_t i = 0; i < f.pixelCount(); ++i) {
      const double v = a.data()[i] + b.data()[i] * std::pow(p, gamma) + noise(rng);
      f.data()[i] = T(std::clamp(std::lround(v), 0L, long(full_scale)));
    }
    frames.push_back(std::move(f));
  }
  return frames;
}

TEST(ResponseFit, RecoversGammaAndCurveFrom8BitCaptures) {
  const auto levels = decode::responseLevels(17);
  ASSERT_EQ(levels.size(), 17u);
  EXPECT_EQ(levels.front(), 0.0);
  EXPECT_EQ(levels.back(), 1.0);
  auto frames = levelCaptures<uint8_t>(levels, 2.2, 255.0, 160, 120, 1.0);
  std::vector<ImageView<const uint8_t>> views;
  for (auto& f : frames) views.push_back(f.cview());
  auto fit = decode::fitResponse(levels, views);
  ASSERT_TRUE(fit.isOk()) << fit.status().message();
  EXPECT_NEAR(fit->model.gamma, 2.2, 0.03);
  EXPECT_LT(fit->gamma_rms, 0.005);
  EXPECT_GT(fit->pixels, 4000u);
  for (std::size_t k = 0; k < levels.size(); ++k) {
    EXPECT_NEAR(fit->model.response[k], std::pow(levels[k], 2.2), 0.006) << levels[k];
  }
  EXPECT_TRUE(fit->model.check().empty());
}

TEST(ResponseFit, RecoversGammaFrom12BitCapturesMsbAligned) {
  const auto levels = decode::responseLevels(9);
  auto frames = levelCaptures<uint16_t>(levels, 1.8, 4095.0, 128, 96, 1.0);
  for (auto& f : frames) {
    for (std::size_t i = 0; i < f.pixelCount(); ++i) f.data()[i] = uint16_t(f.data()[i] << 4);
  }
  std::vector<ImageView<const uint16_t>> views;
  for (auto& f : frames) views.push_back(f.cview());
  auto fit = decode::fitResponse(levels, views, 12);
  ASSERT_TRUE(fit.isOk()) << fit.status().message();
  EXPECT_NEAR(fit->model.gamma, 1.8, 0.02);
}

TEST(ResponseFit, SaysWhatIsWrongWithBadCaptures) {
  const auto levels = decode::responseLevels(5);
  auto frames = levelCaptures<uint8_t>(levels, 2.2, 255.0, 32, 32, 0.0);
  std::vector<ImageView<const uint8_t>> views;
  for (auto& f : frames) views.push_back(f.cview());
  auto expectError = [](const Result<decode::ResponseFit>& r, const std::string& text) {
    ASSERT_FALSE(r.isOk());
    EXPECT_NE(r.status().message().find(text), std::string::npos) << r.status().message();
  };
  expectError(decode::fitResponse({0.0, 0.5, 1.0}, views), "3 response levels but 5 captures");
  expectError(decode::fitResponse({0.1, 0.3, 0.5, 0.7, 1.0}, views), "from 0 (black) to 1 (white)");
  expectError(decode::fitResponse({0.0, 0.5, 0.3, 0.7, 1.0}, views), "must increase");
  // The projector was off: every capture is the black one.
  std::vector<ImageView<const uint8_t>> dark(views.size(), views.front());
  expectError(decode::fitResponse(levels, dark), "is the scene lit by the projector?");
  Image<uint8_t> white(32, 32);
  white.fill(255);
  std::vector<ImageView<const uint8_t>> burnt = views;
  burnt.back() = white.cview();
  expectError(decode::fitResponse(levels, burnt), "saturated");
  Image<uint8_t> small(16, 16);
  std::vector<ImageView<const uint8_t>> mixed = views;
  mixed[2] = small.cview();
  expectError(decode::fitResponse(levels, mixed), "response capture 3 is 16x16");
}

}  // namespace
}  // namespace fringe
