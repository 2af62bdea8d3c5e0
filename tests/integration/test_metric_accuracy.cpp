// Metric reconstruction against ground truth: the virtual rig renders each pattern set on
// scenes at 0.5-1.5 m (1280x1024 camera, 1280x800 projector, 8-bit, read noise sigma 1 DN),
// the real MetricDecoder decodes the frames, and depth is compared pixel by pixel with the
// rig's truth: RMSE (mm), coverage of the lit pixels, outliers (> 5 mm).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>

#include "fringe/capture/virtual_rig.h"
#include "fringe/decode/metric_decoder.h"
#include "test_support.h"

namespace fringe {
namespace {

using capture::GroundTruth;
using decode::AbsoluteMethod;

struct Accuracy {
  double rmse_mm = 0;       // over decoded lit pixels that are not outliers
  double coverage = 0;      // decoded / lit
  double outliers = 0;      // fraction of decoded pixels more than 5 mm off
  uint64_t lit = 0;
};

Accuracy measure(const GroundTruth& truth, const decode::MetricResult& r) {
  Accuracy a;
  uint64_t decoded = 0, outliers = 0, inliers = 0;
  double sum2 = 0;
  for (std::size_t i = 0; i < r.depth.pixelCount(); ++i) {
    const bool lit = truth.visibility.data()[i] == GroundTruth::kLit;
    a.lit += lit;
    const float z = r.depth.data()[i];
    if (!std::isfinite(z)) continue;
    ++decoded;
    const float t = truth.depth.data()[i];
    const double e = std::isfinite(t) ? double(z - t) : 1e9;
    if (std::fabs(e) > 5.0) {
      ++outliers;
    } else if (lit) {
      ++inliers;
      sum2 += e * e;
    }
  }
  a.rmse_mm = inliers ? std::sqrt(sum2 / double(inliers)) : 1e9;
  a.coverage = a.lit ? double(inliers) / double(a.lit) : 0;
  a.outliers = decoded ? double(outliers) / double(decoded) : 1;
  return a;
}

struct Run {
  decode::MetricResult result;
  Accuracy accuracy;
};

// The depth extent of the lit part of a scene, from the rig's own truth.
std::pair<double, double> litDepthRange(const capture::SceneSpec& scene) {
  auto made = capture::VirtualRig::create(decode::defaultVirtualRig(), scene, capture::PhotometricOptions{});
  auto truth = made.value()->truth(0);
  double lo = 1e9, hi = 0;
  const GroundTruth& t = *truth.value();
  for (std::size_t i = 0; i < t.depth.pixelCount(); ++i) {
    if (t.visibility.data()[i] != GroundTruth::kLit) continue;
    lo = std::min(lo, double(t.depth.data()[i]));
    hi = std::max(hi, double(t.depth.data()[i]));
  }
  return {lo, hi};
}

struct CaseResult {
  Accuracy accuracy;
  double z_far = 0;
  double period = 0;
};

// Renders `method`'s pattern set on the scene and decodes it. The working range is the lit
// depth extent +-30 mm; exposure is set so the nearest surface does not saturate, as an
// operator would; period 0 picks the finest period the geometric method allows.
CaseResult runCase(const std::string& scene_text, AbsoluteMethod method, double period,
                   double gamma = 1.0, double pattern_gamma = 1.0,
                   decode::MetricResult* result_out = nullptr) {
  CaseResult out;
  auto scene = capture::parseSceneSpec(scene_text);
  EXPECT_TRUE(scene.isOk()) << scene.status().message();
  const auto [z_near, z_far] = litDepthRange(scene.value());
  out.z_far = z_far;
  const double z_min = z_near - 30.0, z_max = z_far + 30.0;
  capture::PhotometricOptions photometric;
  photometric.projector_response.gamma = gamma;
  photometric.exposure = 0.8 * (z_near / 1000.0) * (z_near / 1000.0);
  const decode::RigCalibration rig = decode::defaultVirtualRig();
  auto made = capture::VirtualRig::create(rig, scene.value(), photometric);
  EXPECT_TRUE(made.isOk()) << made.status().message();
  auto& virtual_rig = *made.value();
  if (period == 0.0) {
    period = std::ceil(1.1 * decode::geometricPeriodFor(rig, decode::FringeOrientation::kVertical, z_min, z_max));
  }
  out.period = period;
  decode::MetricDecodeOptions options;
  options.patterns.method = method;
  options.patterns.period = period;
  options.patterns.gamma = pattern_gamma;
  options.z_min = z_min;
  options.z_max = z_max;
  decode::MetricDecoder decoder;
  const Status prepared = decoder.prepare(rig, options);
  EXPECT_TRUE(prepared.isOk()) << prepared.message();
  if (method == AbsoluteMethod::kGeometric) {
    EXPECT_GE(decoder.geometricMaxDepth(), z_max) << "the period is too fine for this depth window";
  }
  auto patterns = decode::generatePatternSet(decoder.options().patterns);
  EXPECT_TRUE(patterns.isOk());
  std::vector<Image<uint8_t>> frames;
  for (const auto& p : patterns.value()) {
    Image<uint8_t> frame(rig.camera.width, rig.camera.height);
    const Status s = virtual_rig.render(0, p.cview(), frame.view());
    EXPECT_TRUE(s.isOk()) << s.message();
    frames.push_back(std::move(frame));
  }
  std::vector<ImageView<const uint8_t>> views;
  for (const auto& f : frames) views.push_back(f.cview());
  const Status decoded = decoder.decode(views);
  EXPECT_TRUE(decoded.isOk()) << decoded.message();
  auto truth = virtual_rig.truth(0);
  const Accuracy a = measure(*truth.value(), decoder.result());
  out.accuracy = a;
  if (result_out) {
    result_out->depth.reset(decoder.result().width, decoder.result().height);
    std::copy(decoder.result().depth.data(), decoder.result().depth.data() + decoder.result().depth.pixelCount(),
              result_out->depth.data());
  }
  std::printf("accuracy %-15s %-40s period %5.1f  rmse %.3f mm  coverage %.4f  outliers %.5f  (lit %llu)\n",
              decode::toString(method), scene_text.substr(0, 40).c_str(), period, a.rmse_mm, a.coverage,
              a.outliers, static_cast<unsigned long long>(a.lit));
  return out;
}

// A smooth wavy height field, 400 x 400 mm, 60 mm of relief, as an OBJ mesh.
std::string writeWavyMesh(const test::TempDir& dir) {
  const std::string path = dir.file("wavy.obj");
  std::ofstream out(path);
  const int n = 80;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      const double x = -200.0 + 400.0 * i / n, y = -200.0 + 400.0 * j / n;
      const double z = -30.0 * std::cos(x / 200.0 * std::numbers::pi) * std::cos(y / 200.0 * std::numbers::pi);
      out << "v " << x << " " << y << " " << z << "\n";
    }
  }
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i + 1, b = a + 1, c = a + n + 1, d = c + 1;
      out << "f " << a << " " << b << " " << d << "\nf " << a << " " << d << " " << c << "\n";
    }
  }
  return path;
}

struct Case {
  const char* name;
  std::string scene;
  double min_coverage;  // of lit pixels
  double max_outliers = 0.002;
};

std::vector<Case> cases(const std::string& mesh) {
  return {
      {"plane 0.5 m", "plane at=0,0,500 rot=10,-20,0", 0.995},
      {"plane 1.0 m", "plane at=0,0,1000 rot=10,-20,0", 0.995},
      {"plane 1.5 m", "plane at=0,0,1500 rot=10,-20,0", 0.995},
      {"sphere 1.0 m", "sphere r=150 at=0,0,1000 albedo=0.9; plane at=0,0,1250", 0.99},
      {"steps 1.0 m", "steps size=400,400,200 count=4 at=0,0,1000; plane at=0,0,1250", 0.99},
      {"mesh 1.0 m", "mesh file=" + mesh + " at=0,0,1000; plane at=0,0,1200", 0.99},
  };
}

// Expected depth noise for this rig and exposure: sigma_phase = sqrt(2/3) sigma_I / B with
// B ~ 86 DN and sigma_I = 1 DN (+ quantisation) gives about 0.1 mm at 1 m for a 20 px period,
// growing with period and depth squared (disparity fB/Z, fB = 3e5 px mm). Bounds are 3x that
// at the scene's far depth plus 0.1 mm for slanted and curved surfaces.
double rmseBound(double period, double z_far) {
  return 3.0 * 0.1 * (period / 20.0) * (z_far / 1000.0) * (z_far / 1000.0) + 0.1;
}

TEST(MetricAccuracy, GrayCodeAndMultiFrequencyOnEveryScene) {
  test::TempDir dir;
  for (const Case& c : cases(writeWavyMesh(dir))) {
    for (AbsoluteMethod method : {AbsoluteMethod::kGrayCode, AbsoluteMethod::kMultiFrequency}) {
      SCOPED_TRACE(std::string(c.name) + " " + decode::toString(method));
      const CaseResult r = runCase(c.scene, method, 20.0);
      const Accuracy& a = r.accuracy;
      EXPECT_LE(a.rmse_mm, rmseBound(20.0, r.z_far));
      EXPECT_GE(a.coverage, c.min_coverage);
      EXPECT_LE(a.outliers, 0.002);
    }
  }
}

TEST(MetricAccuracy, GeometricConstraintOnEveryScene) {
  // Pixel-wise fringe orders need the whole depth window to fit in one fringe period of
  // disparity (P >= fB (1/z_min - 1/z_max) for baseline B), so the period grows with the
  // window and depth noise with the period. The method's use is a subject of limited depth
  // (a face, a body, an object on a turntable): these scenes span 70-200 mm at 0.5-1.5 m;
  // the period is the finest that covers the lit depth extent +-30 mm.
  test::TempDir dir;
  const std::string mesh = writeWavyMesh(dir);
  const std::vector<Case> geometric_cases = {
      {"plane 0.5 m", "plane at=0,0,500 rot=5,-8,0", 0.995},
      {"plane 1.0 m", "plane at=0,0,1000 rot=5,-8,0", 0.995},
      {"plane 1.5 m", "plane at=0,0,1500 rot=5,-8,0", 0.995},
      // A lone sphere is mostly rim: at grazing incidence the fringe amplitude falls below the
      // noise threshold (coverage) or to a few grey levels, where the coarse period's phase
      // noise reaches 5 mm (outliers).
      {"sphere 1.0 m", "sphere r=120 at=0,0,1000 albedo=0.9", 0.97, 0.005},
      {"steps 1.0 m", "steps size=400,400,100 count=4 at=0,0,1000", 0.99},
      {"mesh 1.0 m", "mesh file=" + mesh + " at=0,0,1000", 0.99},
  };
  for (const Case& c : geometric_cases) {
    SCOPED_TRACE(c.name);
    const CaseResult r = runCase(c.scene, AbsoluteMethod::kGeometric, 0.0);
    const Accuracy& a = r.accuracy;
    EXPECT_LE(a.rmse_mm, rmseBound(r.period, r.z_far));
    EXPECT_GE(a.coverage, c.min_coverage);
    EXPECT_LE(a.outliers, c.max_outliers);
  }
}

}  // namespace
}  // namespace fringe
