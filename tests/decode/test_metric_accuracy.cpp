// Metric reconstruction against ground truth: the virtual rig renders each pattern set on
// scenes at 0.5-1.5 m (1280x1024 camera, 1280x800 projector, 8-bit, read noise sigma 1 DN),
// the real MetricDecoder decodes the frames, and depth is compared pixel by pixel with the
// rig's truth: RMSE (mm), coverage of the lit pixels, outliers (> 5 mm).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <numbers>

#include "fringe/capture/truth_comparison.h"
#include "fringe/capture/virtual_rig.h"
#include "fringe/decode/metric_decoder.h"
#include "fringe/decode/response.h"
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
  const capture::DepthError e = capture::compareWithTruth(r.depth.cview(), truth);
  Accuracy a;
  a.lit = e.lit;
  a.rmse_mm = e.inliers ? e.rmse_mm : 1e9;
  a.coverage = e.coverageOfLit();
  a.outliers = e.decoded ? e.outlierFraction() : 1;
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
  return capture::litDepthRange(*truth.value());
}

struct CaseResult {
  Accuracy accuracy;
  double z_far = 0;
  double period = 0;
  int marker_regions = 0, marker_regions_resolved = 0;
  uint64_t rejected_no_marker = 0;
  decode::ResponseAttenuation attenuation;  // measured by the decode (non-linear chains)
  double response_blur_px = 0;              // the attenuation its tables used
};

// Renders `method`'s pattern set on the scene and decodes it. The working range is the lit
// depth extent +-30 mm; exposure is set so the nearest surface does not saturate, as an
// operator would; period 0 picks the finest period the geometric method allows.
struct ResponseCase {
  double projector_gamma = 1.0;           // what the rig's projector does
  decode::ResponseModel calibrated;       // what the decoder's calibration says it does
  decode::ResponseModel precompensation;  // what the patterns were made for
  double read_noise = 1.0;                // DN, 8-bit
  int bit_depth = 8;
  double camera_blur_px = 0.0;            // the camera's defocus (sigma)
  double response_blur_px = -1.0;         // the decoder's MetricDecodeOptions::response_blur_px
};

// RMS distance of the decoded points from their least-squares plane Z = aX + bY + c, mm.
double planeResidualRms(const decode::MetricResult& r) {
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < r.depth.pixelCount(); ++i) {
    const double z = r.depth.data()[i];
    if (!std::isfinite(z)) continue;
    const Eigen::Vector3d row(r.x.data()[i], r.y.data()[i], 1.0);
    normal += row * row.transpose();
    rhs += row * z;
  }
  const Eigen::Vector3d plane = normal.ldlt().solve(rhs);
  double sum2 = 0;
  uint64_t n = 0;
  for (std::size_t i = 0; i < r.depth.pixelCount(); ++i) {
    const double z = r.depth.data()[i];
    if (!std::isfinite(z)) continue;
    const double e = z - plane.dot(Eigen::Vector3d(r.x.data()[i], r.y.data()[i], 1.0));
    sum2 += e * e;
    ++n;
  }
  // Vertical distance -> distance along the normal.
  return std::sqrt(sum2 / double(std::max<uint64_t>(n, 1))) / std::sqrt(1.0 + plane.head<2>().squaredNorm());
}

// A decode that fails is a test failure unless `decode_status` takes its status.
// `marker_spacing`: the marker set's (kUseLiveSpacing: what the live path gives the window).
constexpr int kUseLiveSpacing = -1;
CaseResult runCase(const std::string& scene_text, AbsoluteMethod method, double period,
                   const ResponseCase& response = {}, double* plane_rms = nullptr,
                   Status* decode_status = nullptr, int marker_spacing = 0) {
  CaseResult out;
  auto scene = capture::parseSceneSpec(scene_text);
  EXPECT_TRUE(scene.isOk()) << scene.status().message();
  const auto [z_near, z_far] = litDepthRange(scene.value());
  out.z_far = z_far;
  const double z_min = z_near - 30.0, z_max = z_far + 30.0;
  capture::PhotometricOptions photometric;
  photometric.projector_response.gamma = response.projector_gamma;
  photometric.read_noise = response.read_noise;
  photometric.bit_depth = response.bit_depth;
  photometric.camera_blur_pixels = response.camera_blur_px;
  photometric.exposure = 0.8 * (z_near / 1000.0) * (z_near / 1000.0);
  decode::RigCalibration rig = decode::defaultVirtualRig();
  auto made = capture::VirtualRig::create(rig, scene.value(), photometric);
  rig.response = response.calibrated;
  EXPECT_TRUE(made.isOk()) << made.status().message();
  auto& virtual_rig = *made.value();
  if (period == 0.0) {
    period = std::ceil(1.1 * decode::geometricPeriodFor(rig, decode::FringeOrientation::kVertical, z_min, z_max));
  }
  out.period = period;
  decode::MetricDecodeOptions options;
  options.patterns.method = method;
  options.patterns.period = period;
  options.patterns.precompensation = response.precompensation;
  options.patterns.marker_spacing =
      marker_spacing == kUseLiveSpacing
          ? decode::markerSpacingFor(rig, options.patterns.orientation, z_min, z_max, period, options.patterns.extent())
          : marker_spacing;
  if (marker_spacing == kUseLiveSpacing)
    options.patterns.marker_families = decode::markerFamiliesFor(options.patterns.marker_spacing);
  options.response_blur_px = response.response_blur_px;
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
  std::vector<Image<uint16_t>> frames16;
  for (const auto& p : patterns.value()) {
    Status s;
    if (response.bit_depth == 8) {
      frames.emplace_back(rig.camera.width, rig.camera.height);
      s = virtual_rig.render(0, p.cview(), frames.back().view());
    } else {
      frames16.emplace_back(rig.camera.width, rig.camera.height);
      s = virtual_rig.render(0, p.cview(), frames16.back().view());
    }
    EXPECT_TRUE(s.isOk()) << s.message();
  }
  std::vector<ImageView<const uint8_t>> views;
  for (const auto& f : frames) views.push_back(f.cview());
  std::vector<ImageView<const uint16_t>> views16;
  for (const auto& f : frames16) views16.push_back(f.cview());
  const Status decoded = response.bit_depth == 8 ? decoder.decode(views) : decoder.decode(views16, response.bit_depth);
  if (decode_status)
    *decode_status = decoded;
  else
    EXPECT_TRUE(decoded.isOk()) << decoded.message();
  auto truth = virtual_rig.truth(0);
  const Accuracy a = measure(*truth.value(), decoder.result());
  out.accuracy = a;
  out.marker_regions = decoder.result().marker_regions;
  out.marker_regions_resolved = decoder.result().marker_regions_resolved;
  out.rejected_no_marker = decoder.result().rejected_no_marker;
  out.attenuation = decoder.responseAttenuation();
  out.response_blur_px = decoder.responseBlurPx();
  if (plane_rms) *plane_rms = planeResidualRms(decoder.result());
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

TEST(MetricAccuracy, EmbeddedMarkerOnConnectedScenes) {
  // Spatial unwrapping + the marker stripe: absolute depth from three frames at the fine
  // period, for any scene whose surface is one connected, smooth region containing the marker
  // (a wall, a face, a body). Depth steps are what spatial unwrapping cannot cross, so the
  // scenes here have none.
  test::TempDir dir;
  const std::string mesh = writeWavyMesh(dir);
  const std::vector<Case> marker_cases = {
      {"plane 0.5 m", "plane at=0,0,500 rot=10,-20,0", 0.99},
      {"plane 1.0 m", "plane at=0,0,1000 rot=10,-20,0", 0.99},
      {"plane 1.5 m", "plane at=0,0,1500 rot=10,-20,0", 0.99},
      {"sphere 1.0 m", "sphere r=150 at=0,0,1000 albedo=0.9", 0.97},
      {"mesh 1.0 m", "mesh file=" + mesh + " at=0,0,1000", 0.99},
  };
  for (const Case& c : marker_cases) {
    SCOPED_TRACE(c.name);
    const CaseResult r = runCase(c.scene, AbsoluteMethod::kMarker, 20.0);
    const Accuracy& a = r.accuracy;
    EXPECT_LE(a.rmse_mm, rmseBound(20.0, r.z_far));
    EXPECT_GE(a.coverage, c.min_coverage);
    EXPECT_LE(a.outliers, 0.002);
  }
}

TEST(MetricAccuracy, UnwrapBandsJoinIntoOneRegionAcrossTheirEdge) {
  // The unwrapping runs in two row bands (metric_decoder.h); a plane that fills the image is
  // one region again after their join, with one order from one marker, and the join removes
  // next to nothing along the edge.
  const CaseResult r = runCase("plane at=0,0,1000 rot=10,-20,0", AbsoluteMethod::kMarker, 20.0);
  EXPECT_EQ(r.marker_regions, 1);
  EXPECT_EQ(r.marker_regions_resolved, 1);
  EXPECT_GE(r.accuracy.coverage, 0.995);
  EXPECT_EQ(r.accuracy.outliers, 0.0);
}

TEST(MetricAccuracy, MarkerMethodDropsRegionsThatDoNotSeeTheMarker) {
  // Two separate objects: the one in the middle carries the marker stripe, the one at the
  // left edge of the view does not. Its fringe order is unknown, so it must get no depth at
  // all rather than a depth off by whole fringes.
  const CaseResult r =
      runCase("plane size=300,300 at=0,0,1000; plane size=150,300 at=-330,0,1000", AbsoluteMethod::kMarker, 20.0);
  EXPECT_GE(r.marker_regions, 2);
  EXPECT_GE(r.marker_regions_resolved, 1);
  EXPECT_LT(r.marker_regions_resolved, r.marker_regions);
  EXPECT_GT(r.rejected_no_marker, 20000u) << "the left plane";
  EXPECT_LE(r.accuracy.outliers, 0.0005);
  EXPECT_GT(r.accuracy.coverage, 0.5);
}

TEST(MetricAccuracy, MarkerStripesAcrossThePatternFindSurfacesTheMiddleOneMisses) {
  // The scene above with the live path's stripes, one every S fringes (S P wider than 1.5 x the
  // window's disparity range, so the window tells them apart): the left plane, which the middle
  // stripe does not cross, finds one of the others and gets its depth, with the right order.
  const CaseResult planes = runCase("plane size=300,300 at=0,0,1000; plane size=150,300 at=-330,0,1000",
                                    AbsoluteMethod::kMarker, 20.0, {}, nullptr, nullptr, kUseLiveSpacing);
  EXPECT_EQ(planes.marker_regions_resolved, planes.marker_regions);
  EXPECT_LT(planes.rejected_no_marker, 1000u);
  EXPECT_GE(planes.accuracy.coverage, 0.98);
  EXPECT_EQ(planes.accuracy.outliers, 0.0);
  EXPECT_LE(planes.accuracy.rmse_mm, rmseBound(20.0, planes.z_far));
  // A sphere right of the middle stripe, before a wall: both surfaces, each by its own stripe.
  const CaseResult sphere = runCase("plane at=0,0,1000; sphere r=100 at=230,0,850", AbsoluteMethod::kMarker, 20.0, {},
                                    nullptr, nullptr, kUseLiveSpacing);
  EXPECT_GE(sphere.accuracy.coverage, 0.97);
  EXPECT_LE(sphere.accuracy.outliers, 0.0005);
  const CaseResult one_stripe =
      runCase("plane at=0,0,1000; sphere r=100 at=230,0,850", AbsoluteMethod::kMarker, 20.0);
  EXPECT_LT(one_stripe.accuracy.coverage, 0.93) << "the middle stripe alone misses the sphere";
}

TEST(MetricAccuracy, WallBesideASphereIsNotUnwrappedFromTheSphereRowByRow) {
  // A sphere left of the middle before a wall, touching it on its right without a shadow
  // between them. Runs of the flood fill crossed the limb where its phase jump looked smooth and
  // carried the sphere's fringe orders into the wall beside it, each row a different number of
  // fringes off; the cuts then found a step between every two rows there and removed that whole
  // stretch of wall (at 640x480, 79 % of lit pixels). Brightness steps, the limb's among them,
  // now stop the fill before it runs.
  const CaseResult c = runCase("plane at=0,0,1000; sphere r=90 at=-170,0,800", AbsoluteMethod::kMarker, 20.0, {},
                               nullptr, nullptr, kUseLiveSpacing);
  std::printf("wall beside a sphere: coverage %.4f, outliers %.5f\n", c.accuracy.coverage, c.accuracy.outliers);
  EXPECT_GE(c.accuracy.coverage, 0.98);
  EXPECT_EQ(c.accuracy.outliers, 0.0);
  EXPECT_LE(c.accuracy.rmse_mm, rmseBound(20.0, c.z_far));
}

TEST(MetricAccuracy, MarkerStripesTooCloseForTheDepthWindowAreRefusedAtPrepare) {
  // Stripes S P apart are told apart only by a window narrower than about (S - 1) P / 1.5 of
  // disparity: a set made for another window must not be decoded as if it fitted.
  decode::MetricDecodeOptions options;
  options.patterns.method = AbsoluteMethod::kMarker;
  options.patterns.period = 20.0;
  options.z_min = 500.0;
  options.z_max = 1500.0;
  const decode::RigCalibration rig = decode::defaultVirtualRig();
  options.patterns.marker_spacing = 8;
  decode::MetricDecoder decoder;
  const Status status = decoder.prepare(rig, options);
  ASSERT_FALSE(status.isOk());
  EXPECT_NE(status.message().find("too close for the depth window"), std::string::npos) << status.message();
  options.patterns.marker_spacing = decode::markerSpacingFor(rig, options.patterns.orientation, options.z_min,
                                                             options.z_max, 20.0, options.patterns.extent());
  if (options.patterns.marker_spacing > 0) {
    EXPECT_TRUE(decoder.prepare(rig, options).isOk());
  }
}

TEST(MetricAccuracy, MarkerMethodNeverGivesASphereAndTheWallBehindItOneOrder) {
  // A sphere before a wall, the marker stripe on the sphere. Where the two touch in the image
  // without a shadow between them, spatial unwrapping can run from the sphere onto the wall
  // across the depth step; the marker then fixes one fringe order for both, and the wall comes
  // out whole fringes (tens of centimetres) off. The decoder cuts the regions at the step;
  // where the step's phase jump is a whole number of fringes along a stretch (nothing in the
  // phase shows it there) the joined region is refused. Either way, no pixel is whole fringes
  // off; where the step separates cleanly both surfaces keep their depth.
  struct StepCase {
    const char* scene;
    double min_coverage;  // 0: refusing the joined region is the right answer
  };
  const StepCase cases[] = {
      {"plane at=0,0,1150; sphere r=150 at=0,0,850", 0.95},
      {"plane at=0,0,1150; sphere r=120 at=40,0,900", 0.95},
      {"plane at=0,0,1100; sphere r=180 at=-30,0,800", 0.0},
      {"plane at=0,0,1200 rot=0,20,0; sphere r=150 at=20,0,900", 0.95},
  };
  for (const StepCase& c : cases) {
    SCOPED_TRACE(c.scene);
    Status decoded;
    const CaseResult r = runCase(c.scene, AbsoluteMethod::kMarker, 20.0, {}, nullptr, &decoded);
    if (!decoded.isOk()) {
      EXPECT_EQ(c.min_coverage, 0.0) << decoded.message();
      EXPECT_NE(decoded.message().find("refused: a depth step runs through"), std::string::npos)
          << decoded.message();
      continue;
    }
    EXPECT_LE(r.accuracy.outliers, 0.001);
    EXPECT_GE(r.accuracy.coverage, c.min_coverage);
  }
}

// Measures the rig projector's response the way `fringe calibrate response` does: uniform
// levels on the scene, captured, fitted.
decode::ResponseFit measureResponse(const std::string& scene_text, double projector_gamma) {
  auto scene = capture::parseSceneSpec(scene_text);
  capture::PhotometricOptions photometric;
  photometric.projector_response.gamma = projector_gamma;
  photometric.exposure = 0.8;
  const decode::RigCalibration rig = decode::defaultVirtualRig();
  auto made = capture::VirtualRig::create(rig, scene.value(), photometric);
  const auto levels = decode::responseLevels(17);
  std::vector<Image<uint8_t>> frames;
  Image<float> pattern(rig.projector.width, rig.projector.height);
  for (double level : levels) {
    pattern.fill(float(level));
    Image<uint8_t> frame(rig.camera.width, rig.camera.height);
    EXPECT_TRUE(made.value()->render(0, pattern.cview(), frame.view()).isOk());
    frames.push_back(std::move(frame));
  }
  std::vector<ImageView<const uint8_t>> views;
  for (const auto& f : frames) views.push_back(f.cview());
  auto fit = decode::fitResponse(levels, views);
  EXPECT_TRUE(fit.isOk()) << fit.status().message();
  return fit.value();
}

TEST(MetricAccuracy, ProjectorGammaRipplesAPlaneUntilCorrected) {
  // A projector of gamma 2.2 shown linear sinusoids: three-phase decoding sees a phase error
  // at three times the fringe frequency, a ripple on a flat wall. Measured response (17
  // uniform levels on the rig, fitted), then either the decoder's phase table or patterns
  // pre-compensated for it.
  const std::string plane = "plane at=0,0,1000 rot=5,-15,0";
  const decode::ResponseFit fit = measureResponse(plane, 2.2);
  std::printf("response fit: gamma %.3f  rms %.4f  pixels %llu\n", fit.model.gamma, fit.gamma_rms,
              static_cast<unsigned long long>(fit.pixels));
  EXPECT_NEAR(fit.model.gamma, 2.2, 0.05);
  for (AbsoluteMethod method : {AbsoluteMethod::kGrayCode, AbsoluteMethod::kGeometric}) {
    SCOPED_TRACE(decode::toString(method));
    const double period = method == AbsoluteMethod::kGeometric ? 0.0 : 20.0;
    ResponseCase linear, raw, table, pre;
    raw.projector_gamma = table.projector_gamma = pre.projector_gamma = 2.2;
    table.calibrated = pre.calibrated = pre.precompensation = fit.model;
    struct Flatness {
      double linear = 0, raw = 0, table = 0, pre = 0;
      CaseResult corrected;
    };
    auto measureAll = [&](double noise, int bits) {
      Flatness f;
      for (ResponseCase* c : {&linear, &raw, &table, &pre}) {
        c->read_noise = noise;
        c->bit_depth = bits;
      }
      runCase(plane, method, period, linear, &f.linear);
      runCase(plane, method, period, raw, &f.raw);
      f.corrected = runCase(plane, method, period, table, &f.table);
      runCase(plane, method, period, pre, &f.pre);
      std::printf("gamma ripple %-10s %2d-bit noise %.0f DN  plane flatness rms: linear projector %.3f mm, gamma "
                  "2.2 uncorrected %.3f mm, phase table %.3f mm, pre-compensated patterns %.3f mm\n",
                  decode::toString(method), bits, noise, f.linear, f.raw, f.table, f.pre);
      return f;
    };
    // Without camera noise, 16-bit: what is left is the systematic error, the ripple, and its
    // cure. The projector's pixel grid (and any defocus) attenuates the fringe's harmonics at
    // short periods; the table measures that on the capture (response.h), and at 20 px still
    // leaves about 2% of the ripple, at the geometric method's long period none (the linear
    // projector's floor). Pre-compensated patterns leave no harmonics to attenuate.
    const Flatness exact = measureAll(0.0, 16);
    EXPECT_GT(exact.raw, 20.0 * exact.linear);
    EXPECT_LE(exact.table, 0.05 * exact.raw);
    if (method == AbsoluteMethod::kGeometric) {
      EXPECT_LE(exact.table, 1.25 * exact.linear + 0.02);
    }
    EXPECT_LE(exact.pre, 1.25 * exact.linear + 0.02);
    // 8-bit with 1 DN of read noise (the camera): the table removes the ripple but cannot restore the signal the
    // gamma curve compressed (the dark half of each fringe is nearly flat, so the phase there
    // rests on fewer grey levels): its noise stays up to 1.8x the linear projector's, which is
    // why pre-compensated patterns are the recommended cure and the table the one for
    // captures already taken. Coverage falls where that noise crosses the 5 mm outlier line
    // at the geometric method's coarse period.
    const Flatness noisy = measureAll(1.0, 8);
    EXPECT_GT(noisy.raw, 3.0 * noisy.table);
    EXPECT_LE(noisy.table, 1.8 * noisy.linear + 0.02);
    EXPECT_LE(noisy.pre, 1.25 * noisy.linear + 0.02);
    EXPECT_GE(noisy.corrected.accuracy.coverage, method == AbsoluteMethod::kGeometric ? 0.98 : 0.99);
  }
}

TEST(MetricAccuracy, PhaseTableMeasuresTheBlurThatWeakensTheHarmonics) {
  // Gamma 2.2 behind 1.5 px of camera defocus, Gray code at 20 px, a wall at 1 m: the blur
  // takes more of the harmonics the gamma curve adds than of the fringe, so a table built from
  // the curve alone over-corrects. The decoder measures the attenuation on the capture's own
  // phase distribution (response.h) and its table then does what pre-compensated patterns do.
  const std::string plane = "plane at=0,0,1000 rot=5,-15,0";
  const decode::ResponseFit fit = measureResponse(plane, 2.2);
  ResponseCase linear, raw, curve_only, measured, pre;
  for (ResponseCase* c : {&linear, &raw, &curve_only, &measured, &pre}) c->camera_blur_px = 1.5;
  raw.projector_gamma = curve_only.projector_gamma = measured.projector_gamma = pre.projector_gamma = 2.2;
  curve_only.calibrated = measured.calibrated = pre.calibrated = pre.precompensation = fit.model;
  curve_only.response_blur_px = 0.0;  // the table of the curve alone
  struct Flatness {
    double linear = 0, raw = 0, curve_only = 0, measured = 0, pre = 0;
    CaseResult with_measured;
  };
  auto measureAll = [&](double noise, int bits) {
    Flatness f;
    for (ResponseCase* c : {&linear, &raw, &curve_only, &measured, &pre}) {
      c->read_noise = noise;
      c->bit_depth = bits;
    }
    runCase(plane, AbsoluteMethod::kGrayCode, 20.0, linear, &f.linear);
    runCase(plane, AbsoluteMethod::kGrayCode, 20.0, raw, &f.raw);
    runCase(plane, AbsoluteMethod::kGrayCode, 20.0, curve_only, &f.curve_only);
    f.with_measured = runCase(plane, AbsoluteMethod::kGrayCode, 20.0, measured, &f.measured);
    const CaseResult p = runCase(plane, AbsoluteMethod::kGrayCode, 20.0, pre, &f.pre);
    EXPECT_FALSE(p.attenuation.estimated) << "pre-compensated patterns leave nothing to correct";
    const decode::ResponseAttenuation& a = f.with_measured.attenuation;
    std::printf("gamma 2.2 behind 1.5 px of blur, %2d-bit noise %.0f DN: plane flatness rms linear %.3f mm, "
                "uncorrected %.3f, curve-only table %.3f, measured table %.3f (blur %.2f projector px, ripple "
                "%.4f -> %.4f rad, curve-only %.4f), pre-compensated %.3f\n",
                bits, noise, f.linear, f.raw, f.curve_only, f.measured, a.blur_periods * 20.0, a.ripple_uncorrected,
                a.ripple_corrected, a.ripple_curve_only, f.pre);
    EXPECT_TRUE(a.estimated);
    EXPECT_GT(a.blur_periods * 20.0, 0.5);
    EXPECT_LT(a.blur_periods * 20.0, 3.0);
    EXPECT_DOUBLE_EQ(f.with_measured.response_blur_px, a.blur_periods * 20.0);
    EXPECT_LT(a.ripple_corrected, 0.3 * a.ripple_curve_only);
    return f;
  };
  const Flatness exact = measureAll(0.0, 16);
  EXPECT_GT(exact.curve_only, 3.0 * exact.measured);
  EXPECT_LE(exact.measured, 1.25 * exact.linear + 0.02);
  EXPECT_LE(exact.pre, 1.25 * exact.linear + 0.02);
  const Flatness noisy = measureAll(1.0, 8);
  EXPECT_GT(noisy.curve_only, 1.5 * noisy.measured);
  EXPECT_LE(noisy.measured, 1.8 * noisy.linear + 0.02);
  EXPECT_GE(noisy.with_measured.accuracy.coverage, 0.99);
}

}  // namespace
}  // namespace fringe

namespace fringe {
namespace {

TEST(MetricAccuracy, TrackedMethodCarriesOrdersPastTheMarkerAndRefusesAPriorThatDisagrees) {
  // The tracked method decoded window by window through a SequentialOrderTrack: the first
  // window's orders come from the marker; a second window whose frames have no stripe at all
  // (plain sinusoids of the same period) is decoded by tracking alone, and without the track it
  // cannot be; a prior one fringe off is outvoted by nothing: it disagrees with the marker and
  // the region is refused, never decoded a period away.
  const std::string scene_text = "plane at=0,0,1000; sphere r=150 at=0,0,850";
  auto scene = capture::parseSceneSpec(scene_text);
  ASSERT_TRUE(scene.isOk());
  capture::PhotometricOptions photometric;
  photometric.exposure = 0.8 * 0.7 * 0.7;
  decode::RigCalibration rig = decode::defaultVirtualRig();
  auto made = capture::VirtualRig::create(rig, scene.value(), photometric);
  ASSERT_TRUE(made.isOk());
  auto render = [&](AbsoluteMethod method) {
    decode::PatternSetSpec spec;
    spec.method = method;
    spec.period = 20.0;
    spec.projector_width = rig.projector.width;
    spec.projector_height = rig.projector.height;
    std::vector<Image<uint8_t>> frames;
    auto patterns = decode::generatePatternSet(spec);
    EXPECT_TRUE(patterns.isOk());
    for (const auto& p : patterns.value()) {
      frames.emplace_back(rig.camera.width, rig.camera.height);
      EXPECT_TRUE((*made)->render(0, p.cview(), frames.back().view()).isOk());
    }
    return frames;
  };
  const auto with_marker = render(AbsoluteMethod::kTracked);
  const auto without_marker = render(AbsoluteMethod::kGeometric);  // the same sinusoids, no stripe
  auto views = [](const std::vector<Image<uint8_t>>& frames) {
    std::vector<ImageView<const uint8_t>> v;
    for (const auto& f : frames) v.push_back(f.cview());
    return v;
  };
  decode::MetricDecodeOptions options;
  options.patterns.method = AbsoluteMethod::kTracked;
  options.patterns.period = 20.0;
  options.z_min = 650.0;
  options.z_max = 1030.0;
  const auto truth = (*made)->truth(0);
  ASSERT_TRUE(truth.isOk());

  decode::MetricDecoder decoder;
  ASSERT_TRUE(decoder.prepare(rig, options).isOk());
  decode::SequentialOrderTrack track;
  decoder.setOrderTrack(&track);
  ASSERT_TRUE(decoder.decode(views(with_marker)).isOk());
  EXPECT_GE(decoder.result().marker_regions_resolved, 1);
  EXPECT_EQ(decoder.result().tracked_regions, 0) << "nothing to track from in the first window";
  // The same window again: the marker and the track agree.
  ASSERT_TRUE(decoder.decode(views(with_marker)).isOk());
  EXPECT_GE(decoder.result().tracked_regions, 1);
  EXPECT_EQ(decoder.result().tracking_refused, 0);
  const Accuracy first = measure(**truth, decoder.result());
  EXPECT_LE(first.outliers, 0.001);
  EXPECT_FALSE(track.previous().empty()) << "the window published its coordinates";

  const Status tracked = decoder.decode(views(without_marker));
  ASSERT_TRUE(tracked.isOk()) << tracked.message();
  EXPECT_EQ(decoder.result().marker_regions_resolved, 0);
  EXPECT_GE(decoder.result().tracked_regions, 1);
  const Accuracy second = measure(**truth, decoder.result());
  std::printf("tracked: marker window coverage %.4f outliers %.5f rmse %.3f; stripe-less window "
              "coverage %.4f outliers %.5f rmse %.3f\n",
              first.coverage, first.outliers, first.rmse_mm, second.coverage, second.outliers,
              second.rmse_mm);
  EXPECT_LE(second.outliers, 0.001);
  EXPECT_GE(second.coverage, 0.95 * first.coverage);
  EXPECT_LE(second.rmse_mm, 0.3);
  {
    // Depth from the window's table (a cubic per pixel) against the exact triangulation the
    // marker method uses, on the same frames.
    decode::MetricDecodeOptions marker_options = options;
    marker_options.patterns.method = AbsoluteMethod::kMarker;
    decode::MetricDecoder marker;
    ASSERT_TRUE(marker.prepare(rig, marker_options).isOk());
    ASSERT_TRUE(marker.decode(views(with_marker)).isOk());
    const Accuracy exact = measure(**truth, marker.result());
    EXPECT_NEAR(first.rmse_mm, exact.rmse_mm, 0.01);
    EXPECT_LE(decoder.geometricTable().max_fit_error_mm, 0.01);
  }

  decode::MetricDecoder alone;  // the same stripe-less window with nothing to track from
  ASSERT_TRUE(alone.prepare(rig, options).isOk());
  EXPECT_FALSE(alone.decode(views(without_marker)).isOk());

  // A prior one fringe off everywhere (as a wrong seed would be): against the marker it loses.
  decode::SequentialOrderTrack wrong;
  Image<float> shifted(rig.camera.width, rig.camera.height);
  for (std::size_t i = 0; i < shifted.pixelCount(); ++i)
    shifted.data()[i] = decoder.result().coordinate.data()[i] + 20.0f;
  wrong.publish(shifted.cview());
  decode::MetricDecoder against;
  ASSERT_TRUE(against.prepare(rig, options).isOk());
  against.setOrderTrack(&wrong);
  const Status refused = against.decode(views(with_marker));
  EXPECT_GE(against.result().tracking_refused, 1);
  if (refused.isOk()) {
    EXPECT_LE(measure(**truth, against.result()).outliers, 0.001);
  }
}

// A moving scene rendered as the tracked method's live stream (frame f shows pattern f mod 3),
// with each frame's true depth (the rig's truth() keeps only its latest).
struct TrackedStream {
  decode::RigCalibration rig = decode::defaultVirtualRig();
  std::unique_ptr<capture::VirtualRig> made;
  decode::MetricDecodeOptions options;
  std::vector<Image<uint8_t>> frames;
  std::vector<Image<float>> truth_depth;
  // Window `newest` (frames newest - 2 .. newest) with its motion reference, numbered `label`
  // (kNoSequence: not numbered).
  Status decode(decode::MetricDecoder& decoder, int newest, uint64_t label) const {
    std::vector<ImageView<const uint8_t>> views(3);
    for (int k = newest - 2; k <= newest; ++k) views[std::size_t(k % 3)] = frames[std::size_t(k)].cview();
    return decoder.decode(views, frames[std::size_t(newest)].cview(), frames[std::size_t(newest - 3)].cview(), label);
  }
};

// The live path's set: the tracked method's stripes every markerSpacingFor() fringes, in
// markerFamiliesFor() families unless `families` says how many.
TrackedStream renderTrackedStream(const std::string& scene_text, double z_min, int count, int width = 0,
                                  int height = 0, int families = 0) {
  TrackedStream s;
  if (width > 0) s.rig = decode::defaultVirtualRig(width, height);
  auto scene = capture::parseSceneSpec(scene_text);
  EXPECT_TRUE(scene.isOk());
  capture::PhotometricOptions photometric;
  photometric.exposure = 0.6;
  auto made = capture::VirtualRig::create(s.rig, scene.value(), photometric);
  EXPECT_TRUE(made.isOk());
  s.made = std::move(made.value());
  s.options.patterns.method = AbsoluteMethod::kTracked;
  s.options.patterns.period = 20.0;
  s.options.z_min = z_min;
  s.options.z_max = 1030.0;
  s.options.patterns.marker_spacing = decode::markerSpacingFor(s.rig, s.options.patterns.orientation, z_min,
                                                               s.options.z_max, 20.0, s.options.patterns.extent());
  EXPECT_GT(s.options.patterns.marker_spacing, 0);
  s.options.patterns.marker_families =
      families > 0 ? families : decode::markerFamiliesFor(s.options.patterns.marker_spacing);
  auto patterns = decode::generatePatternSet(s.options.patterns);
  EXPECT_TRUE(patterns.isOk());
  for (int f = 0; f < count; ++f) {
    s.frames.emplace_back(s.rig.camera.width, s.rig.camera.height);
    EXPECT_TRUE(s.made->render(f, (*patterns)[std::size_t(f % 3)].cview(), s.frames.back().view()).isOk());
    auto truth = s.made->truth(f);
    EXPECT_TRUE(truth.isOk());
    s.truth_depth.emplace_back((*truth)->depth.width(), (*truth)->depth.height());
    std::copy((*truth)->depth.data(), (*truth)->depth.data() + (*truth)->depth.pixelCount(), s.truth_depth.back().data());
  }
  return s;
}

TEST(MetricAccuracy, TrackedMotionReferenceIsTheWindowBeforesOwnPhaseOnlyForTheNextSequence) {
  // A moving sphere decoded window by window with its motion reference: a decoder told the
  // windows' sequence numbers keeps each window's wrapped phase as the next one's reference and
  // gives depth bit-identical to a decoder that recomputes the reference every time; told a
  // wrong number it would use the wrong window's phase (shown: the promise is the caller's);
  // after a gap it recomputes.
  const TrackedStream stream = renderTrackedStream("plane at=0,0,1000; sphere r=150 at=-40,0,850 vel=3,0,-1", 700.0, 8);
  // `label`: the sequence number given for the window (its newest frame's unless a test lies).
  auto decodeWindow = [&](decode::MetricDecoder& d, int newest, bool numbered, int label = -1) {
    const Status status =
        stream.decode(d, newest, numbered ? uint64_t(label >= 0 ? label : newest) : decode::MetricDecoder::kNoSequence);
    EXPECT_TRUE(status.isOk()) << newest << ": " << status.message();
    return std::vector<float>(d.result().depth.data(), d.result().depth.data() + d.result().depth.pixelCount());
  };
  auto sameDepth = [](const std::vector<float>& a, const std::vector<float>& b) {
    uint64_t differ = 0, valid = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      valid += std::isfinite(b[i]);  // b: the reference
      differ += std::isnan(a[i]) ? !std::isnan(b[i]) : a[i] != b[i];
    }
    EXPECT_GT(valid, 40000u);
    return differ;
  };
  decode::MetricDecoder fresh, kept, gap;
  for (decode::MetricDecoder* d : {&fresh, &kept, &gap}) ASSERT_TRUE(d->prepare(stream.rig, stream.options).isOk());
  std::map<int, std::vector<float>> reference;
  for (int newest = 3; newest < 8; ++newest) reference[newest] = decodeWindow(fresh, newest, false);
  EXPECT_GT(fresh.result().rejected_motion + fresh.result().cloud_size, 0u);
  for (int newest = 3; newest < 8; ++newest) {
    SCOPED_TRACE(newest);
    EXPECT_EQ(sameDepth(decodeWindow(kept, newest, true), reference[newest]), 0u);
  }
  // Window 3 passed off as window 4: window 5 then takes window 3's phase as its reference.
  decodeWindow(gap, 3, true, 4);
  EXPECT_GT(sameDepth(decodeWindow(gap, 5, true), reference[5]), 0u)
      << "the kept phase is used without looking at the frames";
  // A gap: after window 3, window 5 recomputes its reference from its frames.
  decodeWindow(gap, 3, true);
  EXPECT_EQ(sameDepth(decodeWindow(gap, 5, true), reference[5]), 0u);
}

TEST(MetricAccuracy, TrackedPixelsUncoveredByMotionGetTheirOrderFromTheirNewSurfaceOrNone) {
  // A sphere moving 4 mm/frame sideways before a wall: every frame uncovers a crescent of wall.
  // A pixel whose window mixes both surfaces (sphere in one of its three frames, wall in
  // another) has no true phase and must get no depth; the first window whose frames and motion
  // reference all show wall follows windows that mixed them, so its prior is wrong or missing:
  // its order must come from the wall around it (that region is tracked), never from where it
  // was.
  constexpr int kFrames = 14;
  const TrackedStream stream = renderTrackedStream("plane at=0,0,1000; sphere r=140 at=-80,0,800 vel=4,0,0", 620.0, kFrames);
  const std::vector<Image<float>>& truth_depth = stream.truth_depth;
  decode::MetricDecoder decoder;
  ASSERT_TRUE(decoder.prepare(stream.rig, stream.options).isOk());
  decode::SequentialOrderTrack track;
  decoder.setOrderTrack(&track);
  uint64_t uncovered = 0, uncovered_decoded = 0, uncovered_wrong = 0;
  uint64_t mixed = 0, mixed_decoded = 0, mixed_wrong = 0, tracked_windows = 0;
  auto wall = [&](int f, std::size_t i) { return truth_depth[std::size_t(f)].data()[i] > 990.0f; };
  auto sphere = [&](int f, std::size_t i) { return truth_depth[std::size_t(f)].data()[i] < 960.0f; };
  for (int newest = 3; newest < kFrames; ++newest) {
    const Status status = stream.decode(decoder, newest, uint64_t(newest));
    ASSERT_TRUE(status.isOk()) << newest << ": " << status.message();
    tracked_windows += decoder.result().tracked_regions > 0;
    if (newest < 5) continue;  // the track has windows behind it from here on
    auto truth = stream.made->truth(newest);
    ASSERT_TRUE(truth.isOk());
    const GroundTruth& now = **truth;
    EXPECT_LE(measure(now, decoder.result()).outliers, 0.002) << newest;
    for (std::size_t i = 0; i < now.depth.pixelCount(); ++i) {
      if (now.visibility.data()[i] != GroundTruth::kLit) continue;
      const float z = decoder.result().depth.data()[i];
      const bool off = std::isfinite(z) && std::fabs(z - now.depth.data()[i]) > 5.0f;
      // Uncovered: the first window whose frames and motion reference (the frame a cycle
      // before) all see wall.
      const bool all_wall = wall(newest, i) && wall(newest - 1, i) && wall(newest - 2, i) && wall(newest - 3, i);
      if (all_wall && sphere(newest - 4, i)) {
        ++uncovered;
        uncovered_decoded += std::isfinite(z);
        uncovered_wrong += off;
      }
      const bool any_wall = wall(newest, i) || wall(newest - 1, i) || wall(newest - 2, i);
      const bool any_sphere = sphere(newest, i) || sphere(newest - 1, i) || sphere(newest - 2, i);
      if (any_wall && any_sphere) {
        ++mixed;
        mixed_decoded += std::isfinite(z);
        mixed_wrong += off;
      }
    }
  }
  auto n = [](uint64_t v) { return static_cast<unsigned long long>(v); };
  std::printf("pixels uncovered by the sphere: %llu, decoded %llu, more than 5 mm off %llu; pixels "
              "whose window mixes sphere and wall: %llu, decoded %llu, more than 5 mm off %llu\n",
              n(uncovered), n(uncovered_decoded), n(uncovered_wrong), n(mixed), n(mixed_decoded), n(mixed_wrong));
  EXPECT_GE(tracked_windows, 8u) << "the windows must carry orders from one to the next";
  EXPECT_GT(uncovered, 300u) << "the motion must uncover wall";
  EXPECT_EQ(uncovered_wrong, 0u) << "an uncovered pixel took an order from where it was";
  // In its first clean window an uncovered pixel's motion tile (16 px here) often still holds
  // sphere, whose rates spread the tile's: 80 of 724 get depth there (332 with 8 px tiles, which
  // let 3 times as many mixed windows keep a wrong depth, below); the rest in the windows after.
  EXPECT_GT(uncovered_decoded, uncovered / 20) << "uncovered wall must rejoin the wall, not stay empty";
  // Of the pixels whose window mixes the two surfaces the motion checks (rate, tile spread,
  // amplitude against the window before, the frame a cycle back against the fit) remove all but
  // about 0.3 %; those few keep a wrong depth (along the sphere's moving outline). Without the
  // last two checks: 3.4 %; with 8 px motion tiles at this size, 0.94 % (793).
  EXPECT_LE(mixed_wrong, mixed / 150) << "a window that mixes two surfaces has no true phase";
}

// The worst figures of a tracked stream's windows from `first_measured` on (decoded in order,
// linked; windows that fail, before anything is seeded, are skipped).
struct StreamWorst {
  double outliers = 0.0, coverage = 1.0, rmse_mm = 0.0;
};
StreamWorst worstOverWindows(const TrackedStream& stream, int first_measured) {
  StreamWorst worst;
  decode::MetricDecoder decoder;
  EXPECT_TRUE(decoder.prepare(stream.rig, stream.options).isOk());
  decode::SequentialOrderTrack track;
  decoder.setOrderTrack(&track);
  for (int newest = 3; newest < int(stream.frames.size()); ++newest) {
    const Status status = stream.decode(decoder, newest, uint64_t(newest));
    if (!status.isOk() || newest < first_measured) continue;
    auto truth = stream.made->truth(newest);
    EXPECT_TRUE(truth.isOk());
    const Accuracy a = measure(**truth, decoder.result());
    worst.outliers = std::max(worst.outliers, a.outliers);
    worst.coverage = std::min(worst.coverage, a.coverage);
    worst.rmse_mm = std::max(worst.rmse_mm, a.rmse_mm);
  }
  return worst;
}

TEST(MetricAccuracy, TrackedHeadJoinedToTheWallByAThinBridgeIsNotGivenTheWallsOrder) {
  // A head at the left of the view before a wall, turning: no stripe of family 0 crosses it,
  // and in some windows the unwrapping runs from the wall onto it through a gap of one pixel in
  // the band removed along its outline. The region then holds the wall (tracked, with the
  // stripes) and the head: one order for both would put the head 176 mm off. The cuts along
  // the outline whose two sides are that one region tell (their sides looked for past the
  // removed band, up to 6 pixels out): the region is refused, its tracked part keeps its order
  // through the votes, and the head takes its own from the other families' stripes (with one
  // family it waited for one, at 90 % of lit pixels).
  const TrackedStream stream =
      renderTrackedStream("plane at=0,0,1000; head at=-300,0,800 sway=4,12,0 period=60", 640.0, 32, 640, 480);
  const StreamWorst worst = worstOverWindows(stream, 6);
  std::printf("head joined to the wall: worst window %.5f outliers, coverage at least %.4f\n", worst.outliers,
              worst.coverage);
  EXPECT_LE(worst.outliers, 0.001);
  EXPECT_GE(worst.coverage, 0.97) << "the wall keeps its depth and the head gets its own";
}

TEST(MetricAccuracy, TrackedHeadBetweenOneFamilysStripesMeetsAnothers) {
  // A head before a wall, turning, 140 mm right of the middle: between two stripes of family 0
  // (17 fringes apart), and cut from the wall by its outline, so nothing orders it from the
  // wall. With one family it gets no depth at all; with three, each in its own bands of rows and
  // 5-6 fringes after the one before, its rows of another family meet a stripe.
  const char* scene = "plane at=0,0,1000; head at=140,0,800 sway=4,12,0 period=60";
  const StreamWorst three = worstOverWindows(renderTrackedStream(scene, 640.0, 24, 640, 480), 6);
  const StreamWorst one = worstOverWindows(renderTrackedStream(scene, 640.0, 24, 640, 480, 1), 6);
  std::printf("head between the stripes: coverage at least %.4f with three families (outliers at most %.5f), "
              "%.4f with one\n", three.coverage, three.outliers, one.coverage);
  EXPECT_GE(three.coverage, 0.95);
  EXPECT_LE(three.outliers, 0.001);
  EXPECT_LT(one.coverage, 0.92) << "the scene no longer shows what families are for";
}

TEST(MetricAccuracy, TrackedSphereMovingThreeMillimetresAFrameKeepsItsSides) {
  // The moving-sphere case of the issue (3 mm/frame sideways, 1 mm/frame nearer, before a wall)
  // at 640x480: once a stripe has seeded the sphere (window 20 here), its sides, where depth
  // changes by 1.5-3 mm/frame, keep their depth. The uncompensated rates and amplitudes the
  // motion checks compare carry the motion's own ripple (up to |omega| of rate and 1 + |omega|
  // of amplitude ratio); with limits that ignored it the sides were taken for occluding edges
  // and removed: windows 24-33 at least 81 % of lit pixels, against 92 % now.
  const TrackedStream stream =
      renderTrackedStream("plane at=0,0,1000; sphere r=120 at=-60,0,850 vel=3,0,-1", 645.0, 34, 640, 480);
  const StreamWorst worst = worstOverWindows(stream, 24);
  std::printf("moving sphere, windows 24-33: coverage at least %.4f, outliers at most %.5f, RMSE at most %.3f mm\n",
              worst.coverage, worst.outliers, worst.rmse_mm);
  EXPECT_GE(worst.coverage, 0.90);
  EXPECT_LE(worst.outliers, 0.001);
  EXPECT_LE(worst.rmse_mm, 0.35);
}


TEST(MetricAccuracy, TrackedSphereMovingAt1280x1024HasItsSidesCompensatedNotWrong) {
  // The moving-sphere case of the issue at the size it names: a fringe is 22.5 camera px there,
  // and the rate a pixel is compensated with, its tile's mean of the phase difference between
  // two windows, carries a ripple twice per fringe that an 8 px tile (0.36 of a fringe) does not
  // average away: the sphere's sides, where depth changes by 3-5 mm/frame, were compensated with
  // rates 0.2 rad/frame off, 0.11-0.19 % of the lit pixels more than 5 mm off in windows 12-29.
  // The tile is sized to the fringes (16 px here, decode::motionTileFor).
  const TrackedStream stream =
      renderTrackedStream("plane at=0,0,1000; sphere r=120 at=-60,0,850 vel=3,0,-1", 645.0, 30, 1280, 1024);
  const StreamWorst worst = worstOverWindows(stream, 12);
  std::printf("moving sphere 1280x1024, windows 12-29: coverage at least %.4f, outliers at most %.5f, RMSE at most "
              "%.3f mm\n", worst.coverage, worst.outliers, worst.rmse_mm);
  EXPECT_LE(worst.outliers, 0.001);
  EXPECT_GE(worst.coverage, 0.92);
  EXPECT_LE(worst.rmse_mm, 0.5);
}

TEST(MetricAccuracy, MotionTileSpansTheSamePartOfAFringeAtEveryCameraSize) {
  // 8 px at 640x480, where the motion limits were tuned (a fringe is 12.5 camera px), 16 at
  // 1280x1024 (22.5 px); a camera that sees a fringe over hundreds of pixels is capped.
  const double period = 20.0;
  auto tile = [&](const decode::RigCalibration& rig) {
    decode::Triangulator triangulator;
    EXPECT_TRUE(triangulator.prepare(rig, decode::FringeOrientation::kVertical).isOk());
    return decode::motionTileFor(triangulator, 645.0, 1030.0, period);
  };
  EXPECT_EQ(tile(decode::defaultVirtualRig(640, 480)), 8);
  EXPECT_EQ(tile(decode::defaultVirtualRig(1280, 1024)), 16);
  decode::RigCalibration zoomed = decode::defaultVirtualRig(1280, 1024);
  zoomed.camera.fx *= 20.0;
  zoomed.camera.fy *= 20.0;
  EXPECT_EQ(tile(zoomed), decode::kMaxMotionTile);
  decode::MetricDecoder decoder;
  const TrackedStream stream = renderTrackedStream("plane at=0,0,1000", 645.0, 4, 1280, 1024);
  ASSERT_TRUE(decoder.prepare(stream.rig, stream.options).isOk());
  EXPECT_EQ(decoder.motionTile(), 16);
}

}  // namespace
}  // namespace fringe
