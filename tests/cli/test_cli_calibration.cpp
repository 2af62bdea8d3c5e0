// `fringe calibrate board|camera|projector|system|check` from the command line: what a user
// types, what the files hold afterwards, and the one-line errors with their exit codes. The
// live window runs on the virtual rig under Xvfb, driven by real key presses (xdotool).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "fringe/io/calibration_file.h"
#include "fringe/io/image_io.h"
#include "fringe/io/writers.h"
#include "test_support.h"

namespace fringe {
namespace {

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(CliCalibration, TheBoardToPrintHasWholePixelSquares) {
  test::TempDir dir;
  const auto r = test::runFringe({"calibrate", "board", "--board", "checker:9x7:25:blank=200", "-o",
                                  dir.file("board.png"), "--dpi", "300"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "print at 100% scale")) << r.out;
  auto image = io::loadImage(dir.file("board.png"));
  ASSERT_TRUE(image.isOk()) << image.status().message();
  // 25 mm at 300 dpi: 295 px squares; a 15 mm border (177 px) round; the 200 mm strip (2360 px).
  EXPECT_EQ(image->width, 9 * 295 + 2360 + 2 * 177);
  EXPECT_EQ(image->height, 7 * 295 + 2 * 177);
  EXPECT_EQ(image->luma8.at(177 + 10, 177 + 10), 0);
  EXPECT_EQ(image->luma8.at(177 + 295 + 10, 177 + 10), 255);
}

TEST(CliCalibration, TheVirtualCameraIsRecoveredAndReported) {
  test::TempDir dir;
  const auto r =
      test::runFringe({"calibrate", "camera", "--virtual", "-o", dir.file("cam.yml"), "--report",
                       dir.file("report.json"), "--save-session", dir.file("views")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::printf("%s", r.out.c_str());
  EXPECT_TRUE(contains(r.out, "reprojection error")) << r.out;
  EXPECT_TRUE(contains(r.out, "coverage of the camera image")) << r.out;
  auto rig = io::readCalibration(dir.file("cam.yml"));
  ASSERT_TRUE(rig.isOk()) << rig.status().message();
  EXPECT_EQ(rig->camera.width, 960);
  EXPECT_NEAR(rig->camera.fx, 1152.0, 1.2);  // 0.1%
  EXPECT_NEAR(rig->camera.cy, 377.9, 2.0);
  const auto report = nlohmann::json::parse(std::ifstream(dir.file("report.json")));
  EXPECT_EQ(report["camera"]["per_view"].size(), 24u);
  EXPECT_LT(report["camera"]["rms_px"].get<double>(), 0.1);
  EXPECT_GT(report["camera"]["coverage"].get<double>(), 0.6);
  EXPECT_EQ(report["camera"]["coverage_map"].size(), 6u);

  // The same views again from the folder, one left out by name.
  const auto again =
      test::runFringe({"calibrate", "camera", "--board", "checker:9x7:25:blank=200", "--images",
                       dir.file("views"), "--exclude", "view-03", "-o", dir.file("cam2.yml")});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_TRUE(contains(again.out, "view view-03: not used: left out (--exclude)")) << again.out;
  EXPECT_TRUE(contains(again.out, "over 23 views")) << again.out;
}

TEST(CliCalibration, BadInputGetsOneLineAndTheRightExitCode) {
  test::TempDir dir;
  // One board view only: refused with the reason.
  ASSERT_EQ(test::runFringe({"calibrate", "camera", "--virtual", "--views", "1", "-o",
                             dir.file("x.yml"), "--save-session", dir.file("one")})
                .exit_code,
            2);
  struct Case {
    std::vector<std::string> args;
    int code;
    std::string says;
  };
  std::ofstream(dir.file("broken.yml")) << "%YAML:1.0\ncamera_matrix: [1, 2\n";
  const std::vector<Case> cases = {
      {{"calibrate", "camera", "--images", dir.file("one"), "-o", dir.file("x.yml")},
       2,
       "missing --board"},
      {{"calibrate", "camera", "--board", "checker:8x8:25", "--images", dir.file("one"), "-o",
        dir.file("x.yml")},
       2,
       "different square counts"},
      {{"calibrate", "camera", "--board", "checker:9x7:25", "--images", dir.file("one"), "-o",
        dir.file("x.yml")},
       2,
       "1 view with the board found"},
      {{"calibrate", "camera", "--board", "checker:9x7:25", "--images", dir.file("nowhere"), "-o",
        dir.file("x.yml")},
       2,
       "no folder"},
      {{"calibrate", "camera", "--board", "checker:9x7:25", "--virtual", "--images",
        dir.file("one"), "-o", dir.file("x.yml")},
       2,
       "give one source"},
      {{"calibrate", "projector", "--virtual", "-o", dir.file("x.yml")}, 2, "missing --calib"},
      {{"calibrate", "projector", "--session", dir.file("nowhere"), "--calib",
        dir.file("broken.yml"), "-o", dir.file("x.yml")},
       2,
       "broken.yml"},
      {{"calibrate", "system", "--session", dir.file("nowhere"), "-o", dir.file("x.yml")},
       2,
       "no session.json"},
      {{"calibrate", "system", "--virtual", "--method", "inverse-camera", "--board",
        "checker:9x7:25", "-o", dir.file("x.yml")},
       2,
       "blank strip"},
      {{"calibrate", "check", "--virtual", "--board", "checker:9x7:25"}, 2, "missing --calib"},
      {{"calibrate", "shape"}, 2, "unknown measurement"},
  };
  for (const auto& c : cases) {
    const auto r = test::runFringe(c.args);
    std::string joined;
    for (const auto& a : c.args) joined += a + " ";
    EXPECT_EQ(r.exit_code, c.code) << joined << "\n" << r.err;
    EXPECT_TRUE(contains(r.err, c.says)) << joined << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << joined << "\n" << r.err;
  }
}

pid_t startInteractive(const std::string& dir) {
  const pid_t child = fork();
  if (child == 0) {
    const int out = ::open((dir + "/out.txt").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = ::open((dir + "/err.txt").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(out, 1);
    dup2(err, 2);
    execl(FRINGE_BINARY, "fringe", "calibrate", "camera", "--virtual", "--interactive", "-o",
          (dir + "/cam.yml").c_str(), "--save-session", (dir + "/views").c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  return child;
}

int waitFor(pid_t child, int seconds) {
  int status = 0;
  const auto t0 = std::chrono::steady_clock::now();
  while (waitpid(child, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(seconds)) {
      kill(child, SIGKILL);
      waitpid(child, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The seed's menu, done as a window: SPACE captures (each view screened at once), Q fits.
TEST(CliCalibration, TheLiveWindowCapturesViewsByKeyAndCalibrates) {
  auto display = test::ensureDisplay();
  ASSERT_TRUE(display.isOk()) << display.status().message();
  test::TempDir dir;
  const pid_t child = startInteractive(dir.path());
  ASSERT_GT(child, 0);
  const std::string window = test::shellOutput(
      "timeout 30 xdotool search --sync --name 'Fringe calibration: camera' | head -1");
  ASSERT_FALSE(window.empty()) << "the camera window never appeared (is xdotool installed?)";
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  for (int i = 0; i < 12; ++i) {
    test::shellOutput("xdotool windowfocus --sync " + window + " key space");
    std::this_thread::sleep_for(std::chrono::milliseconds(600));
  }
  test::shellOutput("xdotool windowfocus --sync " + window + " key q");
  const int code = waitFor(child, 120);
  const std::string out = slurp(dir.file("out.txt"));
  std::printf("%s", out.c_str());
  ASSERT_EQ(code, 0) << slurp(dir.file("err.txt"));
  EXPECT_TRUE(contains(out, "view-01 kept")) << out;
  int kept = 0;
  for (std::size_t at = out.find(" kept"); at != std::string::npos; at = out.find(" kept", at + 1))
    ++kept;
  EXPECT_GE(kept, 8) << out;
  auto rig = io::readCalibration(dir.file("cam.yml"));
  ASSERT_TRUE(rig.isOk()) << rig.status().message();
  EXPECT_NEAR(rig->camera.fx, 1152.0, 0.01 * 1152.0);

  // Escape aborts: nothing written, exit 2, the reason on stderr.
  test::TempDir second;
  const pid_t aborted = startInteractive(second.path());
  const std::string window2 = test::shellOutput(
      "timeout 30 xdotool search --sync --name 'Fringe calibration: camera' | head -1");
  ASSERT_FALSE(window2.empty());
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  test::shellOutput("xdotool windowfocus --sync " + window2 + " key Escape");
  EXPECT_EQ(waitFor(aborted, 60), 2)
      << slurp(second.file("out.txt")) << slurp(second.file("err.txt"));
  EXPECT_TRUE(contains(slurp(second.file("err.txt")), "aborted (Escape)"));
  EXPECT_FALSE(std::filesystem::exists(second.file("cam.yml")));
}

}  // namespace
}  // namespace fringe
