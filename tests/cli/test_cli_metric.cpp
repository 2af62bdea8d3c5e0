// `fringe simulate` and `fringe decode --calib` through the built binary: the README's
// calibrated path end to end against the rig's truth.exr, and each bad input's message/exit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "fringe/io/calibration_file.h"
#include "fringe/io/writers.h"
#include "test_support.h"

namespace fringe {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> framesIn(const std::string& dir) {
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (e.path().extension() == ".png" && std::isdigit(static_cast<unsigned char>(name[0]))) files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

const std::vector<float>& channel(const io::ExrImage& image, const std::string& name) {
  for (const auto& [n, values] : image.channels) {
    if (n == name) return values;
  }
  static const std::vector<float> none;
  ADD_FAILURE() << "no channel " << name;
  return none;
}

std::pair<double, double> depthError(const std::string& truth_exr, const std::string& depth_exr);

TEST(CliMetric, SimulateThenCalibratedDecodeMatchesTheTruth) {
  test::TempDir dir;
  const std::string sim = dir.file("sim"), out = dir.file("out");
  const auto simulated = test::runFringe({"simulate", "-o", sim, "--scene", "sphere r=150 at=0,0,1000; plane at=0,0,1250"});
  ASSERT_EQ(simulated.exit_code, 0) << simulated.err;
  EXPECT_TRUE(fs::exists(sim + "/truth.exr"));
  EXPECT_TRUE(fs::exists(sim + "/calib.yml"));
  std::vector<std::string> args = {"decode", "--calib", sim + "/calib.yml", "-o", out, "--z-min", "800", "--z-max", "1300"};
  const auto frames = framesIn(sim);
  ASSERT_EQ(frames.size(), 17u) << "3 phase + 7 Gray bits with inverses";
  args.insert(args.end(), frames.begin(), frames.end());
  const auto decoded = test::runFringe(args);
  ASSERT_EQ(decoded.exit_code, 0) << decoded.err;
  for (const char* f : {"cloud.ply", "mesh.obj", "depth.exr", "phase.exr", "depth.png", "texture.png", "report.json"}) {
    EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
  }
  const auto [rms, good] = depthError(sim + "/truth.exr", out + "/depth.exr");
  EXPECT_GT(good, 0.98);
  EXPECT_LT(rms, 0.6) << "mm";
  std::ifstream report_file(out + "/report.json");
  const auto report = nlohmann::json::parse(report_file);
  EXPECT_EQ(report["depth_unit"], "mm");
  EXPECT_EQ(report["parameters"]["method"], "graycode");
}

TEST(CliMetric, BadInputsSayWhatIsWrong) {
  test::TempDir dir;
  const std::string sim = dir.file("sim");
  ASSERT_EQ(test::runFringe({"simulate", "-o", sim, "--method", "geometric", "--period", "90"}).exit_code, 0);
  const auto frames = framesIn(sim);
  ASSERT_EQ(frames.size(), 3u);
  // The frame count must match the method's set.
  auto r = test::runFringe({"decode", "--calib", sim + "/calib.yml", "--method", "graycode", "-o", dir.file("o"), frames[0], frames[1], frames[2]});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("graycode set (period 20 px, 1280x800 projector) has 17 frames but 3 images were given"), std::string::npos) << r.err;
  // A malformed calibration file.
  std::ofstream(dir.file("bad.yml")) << "%YAML:1.0\n---\ncamera_width: 1280\n";
  r = test::runFringe({"decode", "--calib", dir.file("bad.yml"), "--method", "geometric", "-o", dir.file("o"), frames[0], frames[1], frames[2]});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("missing key camera_matrix"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  // A scene spec that does not parse.
  r = test::runFringe({"simulate", "-o", dir.file("s2"), "--scene", "sphere r=abc"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("scene object 1 (sphere): r=abc is not a number list"), std::string::npos) << r.err;
  // The geometric method warns when the depth window exceeds what its period resolves.
  r = test::runFringe({"decode", "--calib", sim + "/calib.yml", "--method", "geometric", "--period", "90", "--z-min", "800",
                       "--z-max", "3000", "-o", dir.file("o"), frames[0], frames[1], frames[2]});
  EXPECT_NE(r.err.find("the geometric method resolves depths 800-"), std::string::npos) << r.err;
}

TEST(CliMetric, PatternsWritesTheAbsoluteSets) {
  test::TempDir dir;
  const auto r = test::runFringe({"patterns", "--method", "multifrequency", "--width", "1280", "--height", "800", "--period", "16", "-o", dir.file("p")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(framesIn(dir.file("p")).size(), 9u);
  EXPECT_TRUE(fs::exists(dir.file("p/01-p1408-1.png")));
  // Without --period the set uses this command's documented default, 32 px: 1024 / 32 = 32
  // fringes -> 5 + 1 Gray bits, with inverses 12 frames, plus 3 phase frames.
  const auto g = test::runFringe({"patterns", "--method", "graycode", "-o", dir.file("g")});
  ASSERT_EQ(g.exit_code, 0) << g.err;
  EXPECT_EQ(framesIn(dir.file("g")).size(), 15u);
}

TEST(CliMetric, MarkerMethodFromSimulateToDecode) {
  // Three frames with the marker stripe; decoded absolute, reported with its region counts.
  test::TempDir dir;
  const std::string sim = dir.file("sim"), out = dir.file("out");
  const auto simulated =
      test::runFringe({"simulate", "--method", "marker", "--scene", "plane at=0,0,1000 rot=10,-20,0", "-o", sim});
  ASSERT_EQ(simulated.exit_code, 0) << simulated.err;
  const auto frames = framesIn(sim);
  ASSERT_EQ(frames.size(), 3u);
  std::vector<std::string> args = {"decode", "--calib", sim + "/calib.yml", "--method", "marker", "--formats", "exr",
                                   "-o", out};
  args.insert(args.end(), frames.begin(), frames.end());
  const auto decoded = test::runFringe(args);
  ASSERT_EQ(decoded.exit_code, 0) << decoded.err;
  const auto [rms, good] = depthError(sim + "/truth.exr", out + "/depth.exr");
  EXPECT_LT(rms, 0.4);
  EXPECT_GT(good, 0.99);
  std::ifstream report_file(out + "/report.json");
  const auto report = nlohmann::json::parse(report_file);
  EXPECT_EQ(report["parameters"]["method"], "marker");
  EXPECT_GE(report["marker"]["regions_resolved"].get<int>(), 1);
  // A pattern set too coarse to hold a marker between two flanking fringes.
  const auto coarse = test::runFringe({"patterns", "--method", "marker", "--period", "400", "-o", dir.file("p")});
  EXPECT_EQ(coarse.exit_code, 2);
  EXPECT_NE(coarse.err.find("at least 5 fringes"), std::string::npos) << coarse.err;
}

// RMS of decoded depth minus the rig's truth over lit pixels within 5 mm, and their fraction.
std::pair<double, double> depthError(const std::string& truth_exr, const std::string& depth_exr) {
  auto truth = io::readExr(truth_exr);
  auto depth = io::readExr(depth_exr);
  EXPECT_TRUE(truth.isOk() && depth.isOk());
  if (!truth.isOk() || !depth.isOk()) return {1e9, 0.0};
  const auto& tz = channel(*truth, "Z");
  const auto& vis = channel(*truth, "visibility");
  const auto& z = channel(*depth, "Z");
  uint64_t lit = 0, good = 0;
  double sum2 = 0;
  for (std::size_t i = 0; i < z.size(); ++i) {
    if (vis[i] != 2.0f) continue;
    ++lit;
    if (std::isfinite(z[i]) && std::fabs(z[i] - tz[i]) < 5.0f) {
      ++good;
      sum2 += double(z[i] - tz[i]) * double(z[i] - tz[i]);
    }
  }
  return {good ? std::sqrt(sum2 / double(good)) : 1e9, lit ? double(good) / double(lit) : 0.0};
}

TEST(CliMetric, CalibrateResponseThenDecodeRemovesTheGammaRipple) {
  // The README's gamma workflow: a wall seen through a gamma-2.2 projector, decoded with the
  // plain calibration (wavy), with the measured response (table), and from patterns
  // pre-compensated for it.
  test::TempDir dir;
  const std::string wall = "plane at=0,0,1000 rot=5,-15,0";
  const std::string sim = dir.file("sim"), calib = dir.file("calib-response.yml");
  ASSERT_EQ(test::runFringe({"simulate", "--gamma", "2.2", "--scene", wall, "-o", sim}).exit_code, 0);
  const auto measured = test::runFringe({"calibrate", "response", "--gamma", "2.2", "--scene", wall, "-o", calib});
  ASSERT_EQ(measured.exit_code, 0) << measured.err;
  EXPECT_NE(measured.out.find("gamma 2.2"), std::string::npos) << measured.out;
  auto rig = io::readCalibration(calib);
  ASSERT_TRUE(rig.isOk()) << rig.status().message();
  EXPECT_NEAR(rig->response.gamma, 2.2, 0.05);
  EXPECT_EQ(rig->response.levels.size(), 17u);

  auto decode = [&](const std::string& calibration, const std::string& frames_dir, const std::string& out,
                    std::vector<std::string> extra) {
    std::vector<std::string> args = {"decode", "--calib", calibration, "-o", out, "--formats", "exr"};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto frames = framesIn(frames_dir);
    args.insert(args.end(), frames.begin(), frames.end());
    const auto r = test::runFringe(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r;
  };
  decode(sim + "/calib.yml", sim, dir.file("raw"), {});
  const auto corrected = decode(calib, sim, dir.file("table"), {});
  EXPECT_NE(corrected.out.find("projector response corrected"), std::string::npos) << corrected.out;
  const std::string patterns = dir.file("patterns"), sim_pre = dir.file("sim-pre");
  const auto written = test::runFringe({"patterns", "--method", "graycode", "--period", "20", "--calib", calib,
                                        "--precompensate", "-o", patterns});
  ASSERT_EQ(written.exit_code, 0) << written.err;
  ASSERT_EQ(test::runFringe({"simulate", "--gamma", "2.2", "--scene", wall, "--patterns", patterns, "-o", sim_pre}).exit_code, 0);
  decode(calib, sim_pre, dir.file("pre"), {"--response", "precompensated"});

  const auto [raw_rms, raw_good] = depthError(sim + "/truth.exr", dir.file("raw") + "/depth.exr");
  const auto [table_rms, table_good] = depthError(sim + "/truth.exr", dir.file("table") + "/depth.exr");
  const auto [pre_rms, pre_good] = depthError(sim_pre + "/truth.exr", dir.file("pre") + "/depth.exr");
  std::printf("cli gamma 2.2 wall: depth rmse uncorrected %.3f mm, table %.3f mm, pre-compensated %.3f mm\n", raw_rms,
              table_rms, pre_rms);
  EXPECT_GT(raw_rms, 1.0);  // the ripple: about 2 mm rms at 1 m with a 20 px period
  EXPECT_LT(table_rms, 0.35);
  EXPECT_LT(pre_rms, 0.25);
  EXPECT_GT(table_good, 0.99);
  EXPECT_GT(pre_good, 0.99);
}

TEST(CliMetric, DecodeMeasuresTheBlurThatWeakensTheGammaHarmonics) {
  // The same wall behind 1.5 px of camera defocus: the table of the curve alone
  // (--response-blur 0) over-corrects; by default the decode measures the blur on the capture's
  // own phase and says so in report.json, with the advice to pre-compensate.
  test::TempDir dir;
  const std::string wall = "plane at=0,0,1000 rot=5,-15,0";
  const std::string sim = dir.file("sim"), calib = dir.file("calib-response.yml");
  ASSERT_EQ(test::runFringe({"simulate", "--gamma", "2.2", "--blur", "1.5", "--scene", wall, "-o", sim}).exit_code, 0);
  ASSERT_EQ(test::runFringe({"calibrate", "response", "--gamma", "2.2", "--scene", wall, "-o", calib}).exit_code, 0);
  auto decode = [&](const std::string& out, std::vector<std::string> extra) {
    std::vector<std::string> args = {"decode", "--calib", calib, "-o", out, "--formats", "exr"};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto frames = framesIn(sim);
    args.insert(args.end(), frames.begin(), frames.end());
    const auto r = test::runFringe(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    std::ifstream report_file(out + "/report.json");
    return nlohmann::json::parse(report_file, nullptr, false);
  };
  const nlohmann::json curve_only = decode(dir.file("curve"), {"--response-blur", "0"});
  const nlohmann::json measured = decode(dir.file("measured"), {});
  ASSERT_TRUE(measured.contains("response_correction")) << measured.dump();
  const nlohmann::json& c = measured["response_correction"];
  EXPECT_EQ(c["harmonic_blur"], "measured") << c.dump();
  EXPECT_GT(c["harmonic_blur_px"].get<double>(), 0.5) << c.dump();
  EXPECT_LT(c["phase_ripple_rad"]["corrected"].get<double>(), 0.3 * c["phase_ripple_rad"]["curve_only_table"].get<double>());
  EXPECT_NE(c["advice"].get<std::string>().find("pre-compensated"), std::string::npos);
  EXPECT_EQ(curve_only["response_correction"]["harmonic_blur"], "given");
  EXPECT_EQ(curve_only["response_correction"]["harmonic_blur_px"].get<double>(), 0.0);
  const auto [curve_rms, curve_good] = depthError(sim + "/truth.exr", dir.file("curve") + "/depth.exr");
  const auto [measured_rms, measured_good] = depthError(sim + "/truth.exr", dir.file("measured") + "/depth.exr");
  std::printf("cli gamma 2.2 wall behind 1.5 px of blur: depth rmse curve-only table %.3f mm, measured blur (%.2f px) %.3f mm\n",
              curve_rms, c["harmonic_blur_px"].get<double>(), measured_rms);
  EXPECT_LT(measured_rms, 0.7 * curve_rms);
  EXPECT_GT(measured_good, 0.99);
  const auto bad = test::runFringe({"decode", "--calib", calib, "--response-blur", "-3", "-o", dir.file("bad"),
                                    framesIn(sim).front()});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--response-blur takes auto or 0..50"), std::string::npos) << bad.err;
}

TEST(CliMetric, CalibrateResponseFromCapturedLevels) {
  test::TempDir dir;
  const std::string levels = dir.file("levels"), captures = dir.file("captures"), out = dir.file("c.yml");
  const auto written = test::runFringe({"calibrate", "response", "--write-patterns", levels, "--levels", "9"});
  ASSERT_EQ(written.exit_code, 0) << written.err;
  EXPECT_TRUE(fs::exists(levels + "/level-000.png"));
  EXPECT_TRUE(fs::exists(levels + "/level-128.png"));
  EXPECT_TRUE(fs::exists(levels + "/level-255.png"));
  ASSERT_EQ(test::runFringe({"simulate", "--gamma", "1.8", "--patterns", levels, "-o", captures}).exit_code, 0);
  const auto fitted = test::runFringe({"calibrate", "response", "--captures", captures, "-o", out});
  ASSERT_EQ(fitted.exit_code, 0) << fitted.err;
  auto rig = io::readCalibration(out);
  ASSERT_TRUE(rig.isOk());
  EXPECT_NEAR(rig->response.gamma, 1.8, 0.05);
  EXPECT_EQ(rig->response.levels.size(), 9u);

  auto expectError = [](const test::CommandResult& r, const std::string& text) {
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(text), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line: " << r.err;
  };
  fs::remove(captures + "/level-255.png");
  expectError(test::runFringe({"calibrate", "response", "--captures", captures, "-o", out}),
              "must include level-000.png (black) and level-255.png (white)");
  expectError(test::runFringe({"calibrate", "response", "--captures", dir.file("nowhere"), "-o", out}),
              "cannot read capture folder");
  expectError(test::runFringe({"calibrate", "tea"}), "unknown measurement 'tea'");
  expectError(test::runFringe({"calibrate", "response"}), "missing -o FILE");
  // The projector is off: every level captures as black.
  const std::string dark = dir.file("dark");
  fs::create_directories(dark);
  for (const char* level : {"level-000.png", "level-128.png", "level-255.png"}) {
    fs::copy_file(captures + "/level-000.png", dark + "/" + level);
  }
  expectError(test::runFringe({"calibrate", "response", "--captures", dark, "-o", out}),
              "is the scene lit by the projector?");
  expectError(test::runFringe({"patterns", "--method", "graycode", "--precompensate", "-o", dir.file("p")}),
              "--precompensate needs --calib FILE");
  ASSERT_EQ(test::runFringe({"simulate", "-o", dir.file("s"), "--frames", "1"}).exit_code, 0);
  expectError(test::runFringe({"patterns", "--method", "graycode", "--calib", dir.file("s") + "/calib.yml",
                               "--precompensate", "-o", dir.file("p")}),
              "has no projector response");
  expectError(test::runFringe({"decode", "--calib", dir.file("s") + "/calib.yml", "--response", "magic", "-o",
                               dir.file("d"), captures + "/level-000.png"}),
              "--response");
}

}  // namespace
}  // namespace fringe
