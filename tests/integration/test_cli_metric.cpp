// `fringe simulate` and `fringe decode --calib` through the built binary: the README's
// calibrated path end to end against the rig's truth.exr, and each bad input's message/exit.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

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
  auto truth = io::readExr(sim + "/truth.exr");
  auto depth = io::readExr(out + "/depth.exr");
  ASSERT_TRUE(truth.isOk() && depth.isOk());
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
  EXPECT_GT(double(good) / double(lit), 0.98);
  EXPECT_LT(std::sqrt(sum2 / double(good)), 0.6) << "mm";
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

}  // namespace
}  // namespace fringe
