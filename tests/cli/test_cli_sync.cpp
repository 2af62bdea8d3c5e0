// The sync commands through the fringe binary: software sync in the demo (a free-running
// virtual camera beside the virtual projector), the latency measurement against the virtual
// rig's known latency, the self-check flag, and the errors a user meets (no controller, bad
// options, a camera that never straddles a flash edge).
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>

#include "test_support.h"

namespace fringe {
namespace {

nlohmann::json readJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in, nullptr, false);
}

TEST(CliSync, DemoWithSoftwareSyncMatchesEveryFrameByTime) {
  test::TempDir dir;
  const std::string out = dir.file("demo");
  const auto r = test::runFringe({"demo", "-o", out, "--no-write", "--quiet", "--seconds", "2",
                                  "--size", "320x240", "--loop", "6", "--sync", "software",
                                  "--missed-vsync-every", "30"});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const auto s = readJson(out + "/summary.json");
  ASSERT_TRUE(s.is_object());
  EXPECT_TRUE(s["accounts_for_every_frame"].get<bool>());
  EXPECT_EQ(s["sync"]["frames"].get<uint64_t>(), 120u);
  EXPECT_GE(s["sync"]["assigned"].get<uint64_t>(), 110u) << "centred exposures: nearly all clean";
  EXPECT_GE(s["sync"]["duplicate"].get<uint64_t>(), 2u) << "a missed vsync shows a pattern twice";
  EXPECT_EQ(s["sync"]["mixed"].get<uint64_t>(), 0u);
  EXPECT_LT(s["last_frame_accuracy"]["rmse_mm"].get<double>(), 5.0);
  EXPECT_NE(r.out.find("exposure: each pattern is on screen 16.67 ms"), std::string::npos) << r.out;

  // A camera at 57 fps drifts through the projector's phase: some frames mixed, none decoded
  // wrong (the last frame's accuracy), every frame accounted for.
  const auto drift = test::runFringe({"demo", "-o", out, "--no-write", "--quiet", "--seconds", "3",
                                      "--size", "320x240", "--loop", "6", "--sync", "software",
                                      "--fps", "57", "--self-check"});
  ASSERT_EQ(drift.exit_code, 0) << drift.err << drift.out;
  const auto d = readJson(out + "/summary.json");
  EXPECT_GT(d["sync"]["mixed"].get<uint64_t>(), 10u);
  EXPECT_GT(d["sync"]["assigned"].get<uint64_t>(), 60u);
  EXPECT_TRUE(d["accounts_for_every_frame"].get<bool>());
  EXPECT_EQ(d["self_check"]["realignments"].get<uint64_t>(), 0u) << "nothing slipped";
  EXPECT_EQ(d["self_check"]["contradicted"].get<uint64_t>(), 0u);

  const auto bad = test::runFringe({"demo", "--sync", "genlock", "--no-write"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--sync must be one of"), std::string::npos) << bad.err;
}

TEST(CliSync, CalibrateLatencyRecoversTheVirtualRigsLatency) {
  for (const char* latency : {"30", "47.5"}) {
    const auto r = test::runFringe(
        {"calibrate", "latency", "--virtual", "--latency-ms", latency, "--seconds", "6"});
    ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
    std::smatch m;
    ASSERT_TRUE(std::regex_search(r.out, m, std::regex("measured ([-+0-9.]+) ms off"))) << r.out;
    EXPECT_LT(std::fabs(std::stod(m[1].str())), 0.3) << r.out;
    EXPECT_NE(r.out.find("use --sync-latency-ms"), std::string::npos);
  }
  // Locked to the display in a phase that never straddles an edge: bounded, not measured.
  const auto locked =
      test::runFringe({"calibrate", "latency", "--virtual", "--fps", "60", "--seconds", "3"});
  EXPECT_EQ(locked.exit_code, 2);
  EXPECT_NE(locked.err.find("no camera frame was exposed across a flash edge"), std::string::npos)
      << locked.err;
  const auto neither = test::runFringe({"calibrate", "latency"});
  EXPECT_EQ(neither.exit_code, 2);
  EXPECT_NE(neither.err.find("give --virtual, or --camera"), std::string::npos) << neither.err;
  const auto range = test::runFringe({"calibrate", "latency", "--virtual", "--exposure-ms", "0"});
  EXPECT_EQ(range.exit_code, 2);
  EXPECT_NE(range.err.find("--exposure-ms"), std::string::npos) << range.err;
}

TEST(CliSync, RunWithTimelineSyncNeedsALiveCameraAndItsLatency) {
  test::TempDir dir;
  const auto files =
      test::runFringe({"run", "--source", "images:" + dir.path(), "--calib", dir.file("none.yml"),
                       "-o", dir.file("out"), "--sync", "software"});
  EXPECT_EQ(files.exit_code, 2);
  EXPECT_NE(files.err.find("--sync software needs a live --camera"), std::string::npos)
      << files.err;
  const auto latency =
      test::runFringe({"run", "--camera", "v4l2:/dev/video99", "--calib", dir.file("none.yml"),
                       "-o", dir.file("out"), "--sync", "usb"});
  EXPECT_EQ(latency.exit_code, 2);
  EXPECT_NE(latency.err.find("needs --sync-latency-ms"), std::string::npos) << latency.err;
  EXPECT_NE(latency.err.find("fringe calibrate latency"), std::string::npos);
  const auto mode = test::runFringe({"run", "--camera", "v4l2:/dev/video99", "--sync", "genlock"});
  EXPECT_EQ(mode.exit_code, 2);
  EXPECT_NE(mode.err.find("--sync must be one of"), std::string::npos) << mode.err;
}

TEST(CliSync, SyncCommandsSayWhatIsWrongWithoutAController) {
  // No controller on this machine (the VM suite runs these against the gadget).
  const auto status = test::runFringe({"sync", "status", "--sync-usb", "1209:7777"});
  EXPECT_EQ(status.exit_code, 2);
  EXPECT_NE(status.err.find("no sync controller 1209:7777 found"), std::string::npos) << status.err;
  EXPECT_NE(status.err.find("lsusb -d 1209:7777"), std::string::npos);
  const auto id = test::runFringe({"sync", "test", "--sync-usb", "12:34:56"});
  EXPECT_EQ(id.exit_code, 2);
  EXPECT_NE(id.err.find("--sync-usb wants VID:PID in hex"), std::string::npos) << id.err;
  const auto delay = test::runFringe({"sync", "test", "--trigger-delay-us", "25000",
                                      "--trigger-width-us", "8000", "--sync-usb", "1209:7777"});
  EXPECT_EQ(delay.exit_code, 2);
  EXPECT_NE(delay.err.find("must stay under 32000"), std::string::npos) << delay.err;
  const auto unknown = test::runFringe({"sync", "flash"});
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.err.find("unknown command 'flash'"), std::string::npos);
}

}  // namespace
}  // namespace fringe
