// The fringe binary as a user runs it: outputs, help, and one clear line plus the right exit
// code for each kind of bad input, with nothing half-written.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "fringe/capture/synthetic_fringes.h"
#include "fringe/io/writers.h"
#include "test_support.h"

namespace fringe {
namespace {

namespace fs = std::filesystem;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::size_t countEntries(const std::string& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return 0;
  std::size_t n = 0;
  for (auto& e : fs::directory_iterator(dir)) {
    (void)e;
    ++n;
  }
  return n;
}

// Synthetic captures written once for the whole suite.
class Cli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    capture::SyntheticOptions o;
    o.width = 320;
    o.height = 240;
    o.period_pixels = 16;
    auto cap = capture::renderSyntheticFringes(o);
    ASSERT_TRUE(cap);
    for (int k = 0; k < 3; ++k) {
      ASSERT_TRUE(io::writePng8(dir_->file("p" + std::to_string(k + 1) + ".png"),
                                cap->frames8[std::size_t(k)].cview(), o.width, 1)
                      .isOk());
    }
    Image<uint8_t> dark(320, 240);
    dark.fill(4);
    ASSERT_TRUE(io::writePng8(dir_->file("dark.png"), dark.cview(), 320, 1).isOk());
    Image<uint8_t> small(160, 120);
    small.fill(100);
    ASSERT_TRUE(io::writePng8(dir_->file("small.png"), small.cview(), 160, 1).isOk());
    std::ofstream(dir_->file("corrupt.png")) << "\x89PNG\r\n\x1a\nthis is not really a png";
    std::ofstream(dir_->file("a-file")) << "x";
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string in(const std::string& name) { return dir_->file(name); }
  static std::vector<std::string> goodFrames() {
    return {in("p1.png"), in("p2.png"), in("p3.png")};
  }

  // Runs `fringe decode FRAMES -o OUT EXTRA...`.
  static test::CommandResult decode(const std::vector<std::string>& frames, const std::string& out,
                                    std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"decode"};
    args.insert(args.end(), frames.begin(), frames.end());
    args.push_back("-o");
    args.push_back(out);
    args.insert(args.end(), extra.begin(), extra.end());
    return test::runFringe(args);
  }

  // One line on stderr, starting "fringe decode: ", containing `needle`.
  static void expectOneLineError(const test::CommandResult& r, int code,
                                 const std::string& needle) {
    EXPECT_EQ(r.exit_code, code) << r.err;
    EXPECT_EQ(r.err.rfind("fringe ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  }

  static test::TempDir* dir_;
};
test::TempDir* Cli::dir_ = nullptr;

TEST_F(Cli, DecodeWritesEveryOutputAndAReport) {
  test::TempDir out;
  const auto r = decode(goodFrames(), out.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* name : {"cloud.ply", "mesh.obj", "depth.exr", "phase.exr", "depth.png",
                           "texture.png", "depth-preview.png", "report.json"}) {
    EXPECT_TRUE(fs::exists(out.file(name))) << name;
  }
  EXPECT_EQ(countEntries(out.path()), 8u) << "no temporary files may remain";
  const auto report = nlohmann::json::parse(slurp(out.file("report.json")));
  EXPECT_EQ(report["image"]["width"], 320);
  EXPECT_EQ(report["regions"]["count"], 1);
  EXPECT_GT(report["valid_fraction"].get<double>(), 0.99);
  EXPECT_LT(report["unwrap_inconsistency"].get<double>(), 1e-4);
  EXPECT_EQ(report["orientation"]["value"], "vertical");
  for (const char* stage :
       {"wrap", "quality", "unwrap", "depth_and_cloud", "decode_total", "write"}) {
    EXPECT_TRUE(report["timings_ms"].contains(stage)) << stage;
  }
  const std::string ply = slurp(out.file("cloud.ply"));
  const std::string expected =
      "element vertex " + std::to_string(report["pixels"]["valid"].get<uint64_t>());
  EXPECT_NE(ply.find(expected), std::string::npos);
  EXPECT_NE(r.out.find("decoded 320x240"), std::string::npos) << r.out;
}

TEST_F(Cli, FormatsAndAsciiSelectOutputs) {
  test::TempDir out;
  const auto r =
      decode(goodFrames(), out.path(), {"--formats", "ply", "--ascii", "--unwrap", "fast"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(countEntries(out.path()), 2u);  // cloud.ply + report.json
  EXPECT_NE(slurp(out.file("cloud.ply")).find("format ascii 1.0"), std::string::npos);
}

TEST_F(Cli, HelpDocumentsEveryOption) {
  const auto top = test::runFringe({"--help"});
  EXPECT_EQ(top.exit_code, 0);
  for (const char* c : {"demo", "decode", "patterns", "bench"})
    EXPECT_NE(top.out.find(c), std::string::npos);
  const auto help = test::runFringe({"decode", "--help"});
  EXPECT_EQ(help.exit_code, 0);
  for (const char* o : {"--noise-threshold", "--zscale", "--zskew", "--orientation", "--unwrap",
                        "--formats", "--shift", "--erode", "--min-region", "--levels", "--ascii"}) {
    EXPECT_NE(help.out.find(o), std::string::npos) << o;
  }
  EXPECT_NE(help.out.find("[default: 8]"), std::string::npos);
  EXPECT_EQ(test::runFringe({}).exit_code, 2);
  EXPECT_EQ(test::runFringe({"frobnicate"}).exit_code, 2);
}

TEST_F(Cli, MissingFile) {
  test::TempDir out;
  const auto r = decode({in("p1.png"), in("nope.png"), in("p3.png")}, out.file("o"));
  expectOneLineError(r, 2, "nope.png: no such file");
  EXPECT_FALSE(fs::exists(out.file("o")));
}

TEST_F(Cli, CorruptImage) {
  test::TempDir out;
  const auto r = decode({in("p1.png"), in("corrupt.png"), in("p3.png")}, out.file("o"));
  expectOneLineError(r, 2, "not a readable image");
  EXPECT_FALSE(fs::exists(out.file("o")));
}

// OpenCV's image codecs and video reader bring ~200 libraries; they are a plugin the first
// image read opens, so a fringe start loads none of them (it took 0.42 s with them, 0.05 s
// without). If a change links them into the program again, this says so.
TEST_F(Cli, StartsWithoutOpenCvsImageAndVideoLibraries) {
  const std::string needed = test::shellOutput("ldd " + std::string(FRINGE_BINARY));
  ASSERT_NE(needed.find("libopencv_core"), std::string::npos) << needed;
  EXPECT_EQ(needed.find("libopencv_imgcodecs"), std::string::npos) << needed;
  EXPECT_EQ(needed.find("libopencv_videoio"), std::string::npos) << needed;
}

TEST_F(Cli, AMissingCodecsPluginIsOneClearLine) {
  test::TempDir out;
  const std::string command = "FRINGE_CODECS_PLUGIN=/nonexistent/libfringe_opencv_codecs.so " +
                              std::string(FRINGE_BINARY) + " decode " + in("p1.png") + " " +
                              in("p2.png") + " " + in("p3.png") + " -o " + out.file("o") +
                              " 2>&1 >/dev/null; echo rc=$?";
  const std::string said = test::shellOutput(command);
  EXPECT_NE(said.find("fringe decode: OpenCV's image codecs cannot be loaded: no usable "
                      "libfringe_opencv_codecs.so (tried /nonexistent/libfringe_opencv_codecs.so "
                      "(missing); set FRINGE_CODECS_PLUGIN to its path)"),
            std::string::npos)
      << said;
  EXPECT_EQ(std::count(said.begin(), said.end(), '\n'), 1) << said;
  EXPECT_NE(said.find("rc=1"), std::string::npos) << said;
  EXPECT_FALSE(fs::exists(out.file("o")));
}

TEST_F(Cli, ImagesOfDifferentSizes) {
  test::TempDir out;
  const auto r = decode({in("p1.png"), in("p2.png"), in("small.png")}, out.file("o"));
  expectOneLineError(r, 2, "is 160x120 but image 1 is 320x240");
  EXPECT_FALSE(fs::exists(out.file("o")));
}

TEST_F(Cli, WrongNumberOfFrames) {
  test::TempDir out;
  expectOneLineError(decode({in("p1.png"), in("p2.png")}, out.file("o")), 2,
                     "expected exactly 3 images, got 2");
  expectOneLineError(
      decode({in("p1.png"), in("p2.png"), in("p3.png"), in("p1.png")}, out.file("o")), 2,
      "expected exactly 3 images, got 4");
}

TEST_F(Cli, AllDarkFrames) {
  test::TempDir out;
  const auto r = decode({in("dark.png"), in("dark.png"), in("dark.png")}, out.file("o"));
  expectOneLineError(r, 2, "noise threshold");
  EXPECT_FALSE(fs::exists(out.file("o")));
}

TEST_F(Cli, BadOptionValues) {
  test::TempDir out;
  expectOneLineError(decode(goodFrames(), out.file("o"), {"--zscale", "big"}), 2,
                     "--zscale must be a number");
  expectOneLineError(decode(goodFrames(), out.file("o"), {"--noise-threshold", "300"}), 2,
                     "noise threshold must be 0..255 grey levels");
  expectOneLineError(decode(goodFrames(), out.file("o"), {"--unwrap", "magic"}), 2,
                     "--unwrap must be one of quality, fast");
  expectOneLineError(decode(goodFrames(), out.file("o"), {"--levels", "3.5"}), 2, "whole number");
  expectOneLineError(decode(goodFrames(), out.file("o"), {"--frobnicate"}), 2, "unknown option");
  expectOneLineError(decode(goodFrames(), out.file("o"), {"--formats", "ply,stl"}), 2,
                     "unknown format 'stl'");
  expectOneLineError(test::runFringe({"decode", in("p1.png"), in("p2.png"), in("p3.png")}), 2,
                     "missing -o DIR");
  EXPECT_FALSE(fs::exists(out.file("o")));
}

TEST_F(Cli, StrayArgumentsAreRejectedNotIgnored) {
  expectOneLineError(test::runFringe({"bench", "decode", "stray"}), 2,
                     "unexpected argument 'stray'");
  expectOneLineError(test::runFringe({"demo", "--still", "extra"}), 2,
                     "unexpected argument 'extra'");
  expectOneLineError(test::runFringe({"demo", "extra"}), 2, "unexpected argument 'extra'");
  expectOneLineError(test::runFringe({"patterns", "-o", "x", "more"}), 2,
                     "unexpected argument 'more'");
  expectOneLineError(test::runFringe({"bench", "decode", "--sizes", "10"}), 2, "WIDTHxHEIGHT");
  expectOneLineError(test::runFringe({"bench", "startup", "--runs", "0"}), 2,
                     "--runs must be between 1 and 1000, got 0");
  expectOneLineError(test::runFringe({"bench", "nonesuch"}), 2,
                     "decode, pipeline, record, preview, capture, sync, calibrate or startup");
}

TEST_F(Cli, UnwritableOutputFolder) {
  const auto r = decode(goodFrames(), in("a-file") + "/out");
  expectOneLineError(r, 1, "cannot create output folder");
}

TEST_F(Cli, FullDiskLeavesNoPartialFiles) {
  // A file-size limit makes writes fail the way a full disk does (EFBIG instead of ENOSPC).
  test::TempDir out;
  const std::string command = "ulimit -f 64; '" + std::string(FRINGE_BINARY) + "' decode '" +
                              in("p1.png") + "' '" + in("p2.png") + "' '" + in("p3.png") +
                              "' -o '" + out.path() + "' >'" + out.file("stdout") + "' 2>'" +
                              out.file("stderr") + "'";
  const int status = std::system(("sh -c \"" + command + "\"").c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  const std::string err = slurp(out.file("stderr"));
  EXPECT_NE(err.find("cannot write"), std::string::npos) << err;
  // Whatever exists under a final name is complete; no temporary files remain.
  for (auto& e : fs::directory_iterator(out.path())) {
    const std::string name = e.path().filename().string();
    EXPECT_NE(name[0], '.') << "temporary file left: " << name;
    if (name == "cloud.ply") {
      const std::string ply = slurp(e.path().string());
      EXPECT_EQ(ply.size(), ply.find("end_header\n") + 11 + 15 * 76800) << "cloud.ply is partial";
    }
  }
  EXPECT_FALSE(fs::exists(out.file("report.json")));
}

TEST_F(Cli, PatternsWritesThreeImages) {
  test::TempDir out;
  const auto r =
      test::runFringe({"patterns", "--width", "200", "--height", "100", "--period", "20",
                       "--orientation", "horizontal", "--gamma", "2.2", "-o", out.path()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* name : {"i1.png", "i2.png", "i3.png"}) EXPECT_TRUE(fs::exists(out.file(name)));
  const auto bad = test::runFringe({"patterns", "--period", "1", "-o", out.path()});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("period must be at least 3"), std::string::npos) << bad.err;
}

TEST_F(Cli, DemoDecodesItsOwnSceneExactly) {
  test::TempDir out;
  const auto r = test::runFringe({"demo", "--still", "-o", out.path(), "--size", "320x240"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("0 pixels off by a fringe"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(out.file("capture/phase1.png")));
  EXPECT_TRUE(fs::exists(out.file("cloud.ply")));
}

}  // namespace
}  // namespace fringe
