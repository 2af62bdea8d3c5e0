// `fringe demo` and `fringe run` through the built binary: headless, bounded in time, every
// frame accounted for in summary.json; SIGINT stops it cleanly with the files complete.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <thread>

#include "fringe/io/writers.h"
#include "test_support.h"

namespace fringe {
namespace {

namespace fs = std::filesystem;

nlohmann::json readJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

TEST(CliLive, DemoRunsHeadlessAndAccountsForEveryFrame) {
  test::TempDir dir;
  const std::string out = dir.file("demo");
  const auto r =
      test::runFringe({"demo", "-o", out, "--seconds", "1", "--size", "320x240", "--loop", "12",
                       "--export-frames"});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const auto summary = readJson(out + "/summary.json");
  EXPECT_TRUE(summary["accounts_for_every_frame"].get<bool>());
  EXPECT_EQ(summary["frames_in"].get<uint64_t>(), 60u);
  const uint64_t depth = summary["depth_frames_out"].get<uint64_t>();
  EXPECT_GE(depth, 50u) << "a 320x240 geometric decode keeps up with 60 fps with room to spare";
  EXPECT_EQ(summary["writer"]["written"].get<uint64_t>() +
                summary["writer"]["dropped_queue_full"].get<uint64_t>(),
            depth);
  EXPECT_LT(summary["last_frame_accuracy"]["rmse_mm"].get<double>(), 5.0);
  // The written frames: header attributes and channels.
  std::string first;
  for (const auto& e : fs::directory_iterator(out)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("depth-", 0) == 0 && (first.empty() || name < first)) first = name;
  }
  ASSERT_FALSE(first.empty());
  auto exr = io::readExr(out + "/" + first);
  ASSERT_TRUE(exr.isOk()) << exr.status().message();
  bool has_sequence = false;
  for (const auto& [k, v] : exr->attributes) {
    if (k == "fringe_sequence") has_sequence = v == std::to_string(std::stoull(first.substr(6, 8)));
  }
  EXPECT_TRUE(has_sequence);
  EXPECT_EQ(exr->channels.size(), 2u);
  EXPECT_NE(r.out.find("camera"), std::string::npos) << "statistics lines";
}

// The main job loses nothing by default: the take goes to one compact MCAP file (no per-frame
// EXR export that a disk cannot keep up with), and the last lines say how to open it.
TEST(CliLive, DemoRecordsTheTakeByDefaultAndSaysHowToOpenIt) {
  test::TempDir dir;
  const std::string out = dir.file("demo");
  const auto r = test::runFringe(
      {"demo", "-o", out, "--seconds", "1", "--size", "320x240", "--loop", "12", "--ring", "64"});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const std::string take = out + "/take.mcap";
  ASSERT_TRUE(fs::exists(take)) << r.out;
  for (const auto& e : fs::directory_iterator(out)) {
    EXPECT_NE(e.path().filename().string().rfind("depth-", 0), 0u) << "no per-frame export";
  }
  const auto summary = readJson(out + "/summary.json");
  const uint64_t depth = summary["depth_frames_out"].get<uint64_t>();
  EXPECT_GE(depth, 50u);
  EXPECT_EQ(summary["recorder"]["recorded"].get<uint64_t>(), depth) << "nothing dropped";
  EXPECT_EQ(r.out.find("fell behind"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("fringe view " + take), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("fringe export " + take), std::string::npos) << r.out;
  const auto info = test::runFringe({"info", take, "--json"});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const auto j = nlohmann::json::parse(info.out);
  EXPECT_TRUE(j["closed_cleanly"].get<bool>());
  EXPECT_EQ(j["messages_per_topic"]["/fringe/depth"].get<uint64_t>(), depth);
}

// The live options are bound to the pipeline's and the recorder's fields and checked by their
// own check(): every problem in one line, before the rig renders anything.
TEST(CliLive, EveryBadLiveOptionIsReportedAtOnceBeforeRendering) {
  test::TempDir dir;
  const auto start = std::chrono::steady_clock::now();
  const auto r = test::runFringe({"demo", "-o", dir.file("d"), "--workers", "0", "--ring", "1",
                                  "--record-segment-mb", "0.5", "--temporal-filter", "2"});
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(r.exit_code, 2) << r.err;
  for (const char* expected : {"decode workers must be 1..16", "the camera ring needs 2..1024",
                               "alpha must be 0..1", "segments must be at least 1 MB"}) {
    EXPECT_NE(r.err.find(expected), std::string::npos) << expected << " in: " << r.err;
  }
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_LT(seconds, 10.0) << "refused before the virtual rig rendered its frames";
  const auto typo = test::runFringe({"demo", "--workers", "two"});
  EXPECT_EQ(typo.exit_code, 2);
  EXPECT_NE(typo.err.find("--workers must be a whole number, got 'two'"), std::string::npos)
      << typo.err;
  const auto help = test::runFringe({"demo", "--help"});
  EXPECT_NE(help.out.find("--ring FRAMES"), std::string::npos);
  EXPECT_NE(help.out.find("camera ring buffer size [default: 8]"), std::string::npos) << help.out;
  EXPECT_NE(help.out.find("[default: off]"), std::string::npos) << "--temporal-filter off";
}

// The live contract's bad input: one line naming the problem, exit code 2, nothing written.
TEST(CliLive, PatternsLiveAndTheBenchsMethodListRefuseBadInput) {
  test::TempDir dir;
  const struct {
    std::vector<std::string> args;
    std::string expected;
  } cases[] = {
      {{"patterns", "--live", "--method", "graycode", "-o", dir.file("a")}, "give it or --method, not both"},
      {{"patterns", "--live", "--z-min", "900", "--z-max", "800", "-o", dir.file("b")},
       "--z-min and --z-max must be depths with 0 < z-min < z-max"},
      {{"patterns", "--live", "--calib", dir.file("missing.yml"), "-o", dir.file("c")}, "missing.yml"},
      {{"bench", "pipeline", "--methods", "tracked,graycode"}, "'graycode' is not a live method"},
  };
  for (const auto& c : cases) {
    const auto r = test::runFringe(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.expected << ": " << r.err;
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << "wanted '" << c.expected << "' in: " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir.file("a")) || fs::exists(dir.file("b")) || fs::exists(dir.file("c")));
}

// A depth EXR written by fringe run against a simulate truth.exr: lit pixels (visibility 2),
// those with depth, those more than 5 mm off, and the RMSE of the rest.
struct ExrDepthError {
  uint64_t lit = 0, decoded = 0, outliers = 0;
  double rmse_mm = 1e9;
};
ExrDepthError compareExrWithTruth(const std::string& depth_path, const std::string& truth_path) {
  ExrDepthError out;
  auto depth = io::readExr(depth_path);
  auto truth = io::readExr(truth_path);
  EXPECT_TRUE(depth.isOk()) << depth.status().message();
  EXPECT_TRUE(truth.isOk()) << truth.status().message();
  if (!depth.isOk() || !truth.isOk() || depth->channels.empty()) return out;
  const auto& z = depth->channels[0].second;
  const std::vector<float>* true_z = nullptr;
  const std::vector<float>* visibility = nullptr;
  for (const auto& [name, values] : truth->channels) {
    if (name == "Z") true_z = &values;
    if (name == "visibility") visibility = &values;
  }
  EXPECT_TRUE(true_z && visibility && true_z->size() == z.size());
  if (!true_z || !visibility || true_z->size() != z.size()) return out;
  double sum2 = 0;
  for (std::size_t i = 0; i < z.size(); ++i) {
    if ((*visibility)[i] != 2.0f) continue;
    ++out.lit;
    if (!std::isfinite(z[i])) continue;
    ++out.decoded;
    const double e = double(z[i]) - double((*true_z)[i]);
    if (std::fabs(e) > 5.0) {
      ++out.outliers;
      continue;
    }
    sum2 += e * e;
  }
  out.rmse_mm = std::sqrt(sum2 / double(std::max<uint64_t>(out.decoded - out.outliers, 1)));
  return out;
}

// The live default's contract: `fringe patterns --live` writes the cycle the live commands
// decode by default (sorted names = projection order), and `fringe run --source images:` with
// no --method decodes a capture of it in which frame i shows pattern i mod N.
TEST(CliLive, PatternsLiveWritesTheCycleRunDecodesByDefault) {
  test::TempDir dir;
  const std::string live = dir.file("live"), sim = dir.file("sim"), out = dir.file("run");
  const auto written = test::runFringe({"patterns", "--live", "--z-min", "650", "--z-max", "1030", "-o", live});
  ASSERT_EQ(written.exit_code, 0) << written.err;
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(live)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"01-phase-1.png", "02-phase-2.png", "03-phase-3.png"}));
  EXPECT_NE(written.out.find("tracked"), std::string::npos) << written.out;
  ASSERT_EQ(test::runFringe({"simulate", "--patterns", live, "--frames", "8", "--scene",
                             "plane at=0,0,1000; sphere r=150 at=0,0,850", "-o", sim})
                .exit_code,
            0);
  const auto r = test::runFringe({"run", "--source", "images:" + sim, "--calib", sim + "/calib.yml",
                                  "--z-min", "650", "--z-max", "1030", "-o", out, "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const auto summary = readJson(out + "/summary.json");
  EXPECT_EQ(summary["depth_frames_out"].get<uint64_t>(), 6u);
  const ExrDepthError e = compareExrWithTruth(out + "/depth-00000007.exr", sim + "/truth.exr");
  std::printf("patterns --live + run: %llu of %llu lit pixels, RMSE %.3f mm, %llu outliers\n",
              static_cast<unsigned long long>(e.decoded), static_cast<unsigned long long>(e.lit),
              e.rmse_mm, static_cast<unsigned long long>(e.outliers));
  EXPECT_GE(double(e.decoded), 0.9 * double(e.lit));
  EXPECT_LE(e.rmse_mm, 0.3) << "a 20 px fringe: the geometric default's period here would be ~300 px";
  EXPECT_EQ(e.outliers, 0u);
  // Stripes too close for the window cannot be told apart: one line, exit 2, no output (the
  // pipeline that failed to build stops without ever starting its stages).
  const auto close = test::runFringe({"run", "--source", "images:" + sim, "--calib", sim + "/calib.yml", "--z-min",
                                      "650", "--z-max", "1030", "--marker-spacing", "5", "-o", dir.file("close"),
                                      "--quiet"});
  EXPECT_EQ(close.exit_code, 2) << close.err;
  EXPECT_NE(close.err.find("too close for the depth window 650-1030 mm"), std::string::npos) << close.err;
  EXPECT_EQ(std::count(close.err.begin(), close.err.end(), '\n'), 1) << close.err;
  const auto odd = test::runFringe({"run", "--source", "images:" + sim, "--calib", sim + "/calib.yml",
                                    "--marker-spacing", "2", "-o", dir.file("odd"), "--quiet"});
  EXPECT_EQ(odd.exit_code, 2) << odd.err;
  EXPECT_NE(odd.err.find("marker spacing must be 0 (one stripe) or 4..4096 fringes"), std::string::npos) << odd.err;
  const auto crowded = test::runFringe({"run", "--source", "images:" + sim, "--calib", sim + "/calib.yml",
                                        "--marker-spacing", "5", "--marker-families", "3", "-o", dir.file("crowded"),
                                        "--quiet"});
  EXPECT_EQ(crowded.exit_code, 2) << crowded.err;
  EXPECT_NE(crowded.err.find("3 marker families need a marker spacing of at least 6 fringes"), std::string::npos)
      << crowded.err;
  EXPECT_EQ(std::count(crowded.err.begin(), crowded.err.end(), '\n'), 1) << crowded.err;
  const auto many = test::runFringe({"run", "--source", "images:" + sim, "--calib", sim + "/calib.yml",
                                     "--marker-families", "9", "-o", dir.file("many"), "--quiet"});
  EXPECT_EQ(many.exit_code, 2) << many.err;
  EXPECT_NE(many.err.find("marker families must be 1..4"), std::string::npos) << many.err;
  EXPECT_FALSE(fs::exists(dir.file("close")) || fs::exists(dir.file("odd")) || fs::exists(dir.file("crowded")) ||
               fs::exists(dir.file("many")));

  // A calibration with a measured projector response (gamma 2.2): the live cycle is written
  // pre-compensated for it, and run decodes it so by default.
  const std::string gamma_calib = dir.file("gamma.yml");
  {
    std::ifstream in(sim + "/calib.yml");
    std::ofstream calib(gamma_calib);
    std::string line;
    while (std::getline(in, line))
      calib << (line.rfind("response_gamma:", 0) == 0 ? "response_gamma: 2.2" : line) << "\n";
  }
  const std::string live_gamma = dir.file("live-gamma"), sim_gamma = dir.file("sim-gamma");
  const auto compensated = test::runFringe({"patterns", "--live", "--calib", gamma_calib, "--z-min", "650",
                                            "--z-max", "1030", "-o", live_gamma});
  ASSERT_EQ(compensated.exit_code, 0) << compensated.err;
  EXPECT_NE(compensated.out.find("pre-compensated"), std::string::npos) << compensated.out;
  ASSERT_EQ(test::runFringe({"simulate", "--calib", gamma_calib, "--gamma", "2.2", "--patterns", live_gamma,
                             "--frames", "5", "--scene", "plane at=0,0,1000; sphere r=150 at=0,0,850", "-o",
                             sim_gamma})
                .exit_code,
            0);
  const std::string out_gamma = dir.file("run-gamma");
  const auto decoded_gamma = test::runFringe({"run", "--source", "images:" + sim_gamma, "--calib", gamma_calib,
                                              "--z-min", "650", "--z-max", "1030", "-o", out_gamma, "--quiet"});
  ASSERT_EQ(decoded_gamma.exit_code, 0) << decoded_gamma.err;
  const ExrDepthError g = compareExrWithTruth(out_gamma + "/depth-00000004.exr", sim + "/truth.exr");
  std::printf("gamma 2.2 projector, pre-compensated live cycle: %llu of %llu lit pixels, RMSE %.3f mm\n",
              static_cast<unsigned long long>(g.decoded), static_cast<unsigned long long>(g.lit), g.rmse_mm);
  EXPECT_GE(double(g.decoded), 0.9 * double(g.lit));
  EXPECT_LE(g.rmse_mm, 0.3);
  EXPECT_EQ(g.outliers, 0u);
}

TEST(CliLive, RunDecodesARecordedSequenceWithoutLosingAFrame) {
  test::TempDir dir;
  const std::string sim = dir.file("sim"), out = dir.file("run");
  ASSERT_EQ(test::runFringe({"simulate", "--method", "geometric", "--period", "120", "--frames",
                             "15", "--scene", "plane at=0,0,1000 rot=5,-8,0", "-o", sim})
                .exit_code,
            0);
  const auto r = test::runFringe({"run", "--source", "images:" + sim, "--calib", sim + "/calib.yml",
                                  "--method", "geometric", "--period", "120", "--z-min", "900", "--z-max", "1100", "-o", out,
                                  "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const auto summary = readJson(out + "/summary.json");
  EXPECT_TRUE(summary["accounts_for_every_frame"].get<bool>());
  EXPECT_EQ(summary["frames_in"].get<uint64_t>(), 15u);
  EXPECT_EQ(summary["depth_frames_out"].get<uint64_t>(), 13u);
  EXPECT_EQ(summary["writer"]["written"].get<uint64_t>(), 13u)
      << "offline: the writer is waited for";
  EXPECT_TRUE(fs::exists(out + "/depth-00000014.exr"));
  // Camera rate and offset: each pattern held for 2 frames, cycle starting at frame 1.
  const std::string doubled = dir.file("doubled");
  fs::create_directories(doubled);
  std::vector<std::string> frames;
  for (const auto& e : fs::directory_iterator(sim)) {
    if (e.path().extension() == ".png") frames.push_back(e.path().string());
  }
  std::sort(frames.begin(), frames.end());
  int n = 0;
  fs::copy_file(frames[2], doubled + "/f000.png");  // a stray frame before the cycle
  for (const auto& f : frames) {
    for (int k = 0; k < 2; ++k) {
      char name[32];
      std::snprintf(name, sizeof(name), "/f%03d.png", ++n);
      fs::copy_file(f, doubled + name);
    }
  }
  const auto r2 = test::runFringe({"run", "--source", "images:" + doubled, "--calib",
                                   sim + "/calib.yml", "--method", "geometric", "--period", "120", "--z-min", "900",
                                   "--z-max", "1100", "--frames-per-pattern", "2", "--first-phase",
                                   "1", "-o", dir.file("run2"), "--quiet", "--no-write"});
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  const auto s2 = readJson(dir.file("run2") + "/summary.json");
  EXPECT_EQ(s2["frames_in"].get<uint64_t>(), 15u);
  EXPECT_EQ(s2["depth_frames_out"].get<uint64_t>(), 13u);
  // Bad sources: one line each, exit 2.
  const auto missing = test::runFringe({"run", "--source", "images:" + dir.file("nowhere"),
                                        "--calib", sim + "/calib.yml", "-o", out});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("no such folder"), std::string::npos) << missing.err;
  const auto kind =
      test::runFringe({"run", "--source", "camera0", "--calib", sim + "/calib.yml", "-o", out});
  EXPECT_EQ(kind.exit_code, 2);
  EXPECT_NE(kind.err.find("images:DIR, video:FILE or recording:FILE"), std::string::npos)
      << kind.err;
}

TEST(CliLive, RunDecodesAVideoFile) {
  // Recorded fringe video: the simulated frames in a lossless FFV1 video (OpenCV's FFmpeg
  // writer), decoded through the pipeline like the image folder.
  test::TempDir dir;
  const std::string sim = dir.file("sim"), video = dir.file("take.mkv");
  ASSERT_EQ(test::runFringe({"simulate", "--method", "geometric", "--period", "120", "--frames",
                             "12", "--scene", "plane at=0,0,1000 rot=5,-8,0", "-o", sim})
                .exit_code,
            0);
  std::vector<std::string> frames;
  for (const auto& e : fs::directory_iterator(sim)) {
    if (e.path().extension() == ".png") frames.push_back(e.path().string());
  }
  std::sort(frames.begin(), frames.end());
  {
    cv::VideoWriter writer(video, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('F', 'F', 'V', '1'), 60.0,
                           cv::Size(1280, 1024), false);
    ASSERT_TRUE(writer.isOpened())
        << "OpenCV's FFmpeg writer with FFV1 (libopencv-videoio, FFmpeg)";
    for (const auto& f : frames) writer.write(cv::imread(f, cv::IMREAD_GRAYSCALE));
  }
  const auto r = test::runFringe(
      {"run", "--source", "video:" + video, "--calib", sim + "/calib.yml", "--method", "geometric", "--period", "120",
       "--z-min", "900", "--z-max", "1100", "-o", dir.file("out"), "--quiet", "--no-write"});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const auto summary = readJson(dir.file("out") + "/summary.json");
  EXPECT_EQ(summary["frames_in"].get<uint64_t>(), 12u);
  EXPECT_EQ(summary["depth_frames_out"].get<uint64_t>(), 10u);
  EXPECT_TRUE(summary["accounts_for_every_frame"].get<bool>());
  const auto bad = test::runFringe({"run", "--source", "video:" + sim + "/calib.yml", "--calib",
                                    sim + "/calib.yml", "-o", dir.file("bad")});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("not a readable video"), std::string::npos) << bad.err;
}

TEST(CliLive, CameraOptionsAndTheirConfigFileSayWhatIsWrong) {
  // No camera on this machine: every case fails before streaming, with one line naming the
  // problem (the VM suite runs the cameras themselves).
  test::TempDir dir;
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir.file(name)) << text;
    return dir.file(name);
  };
  ASSERT_EQ(
      test::runFringe({"simulate", "--method", "geometric", "--frames", "3", "-o", dir.file("sim")})
          .exit_code,
      0);
  const struct {
    std::vector<std::string> args;
    std::string expected;
  } cases[] = {
      {{"--camera", "usb:0"}, "--camera takes v4l2:PATH"},
      {{"--camera", "v4l2:/dev/fringe-no-camera"}, "no such camera device: /dev/fringe-no-camera"},
      {{"--camera", "v4l2:/dev/null"}, "/dev/null is not a V4L2 device"},
      {{"--camera", "v4l2:/dev/null", "--source", "images:x"},
       "give --source or --camera, not both"},
      {{"--camera", "v4l2:/dev/null", "--camera-control", "exposure"},
       "--camera-control takes NAME=VALUE"},
      {{"--camera", "v4l2:/dev/null", "--camera-buffers", "1"}, "camera-buffers"},
      {{"--camera", "v4l2:/dev/null", "--camera-format", "BA81"}, "unknown camera format 'BA81'"},
      {{"--camera-config", dir.file("missing.json")}, "cannot open camera config"},
      {{"--camera-config", write("a.json", "[1, 2]")}, "is not a JSON object"},
      {{"--camera-config", write("b.json", "{\"exposure\": 3}")},
       "unknown key \"exposure\" (known: camera, format"},
      {{"--camera-config", write("c.json", "{\"controls\": {\"gain\": \"high\"}}")},
       "control \"gain\" must be an integer"},
      {{"--camera-config", write("d.json", "{\"fps\": \"fast\", \"camera\": \"v4l2:/dev/null\"}")},
       "--camera-fps"},
      {{"--camera-config",
        write("e.json", "{\"camera\": \"v4l2:/dev/fringe-from-config\", \"fps\": 30}")},
       "no such camera device: /dev/fringe-from-config"},
      // The command line wins over the file.
      {{"--camera-config", dir.file("e.json"), "--camera", "v4l2:/dev/fringe-from-command-line"},
       "no such camera device: /dev/fringe-from-command-line"},
  };
  for (const auto& c : cases) {
    std::vector<std::string> args = {"run", "--calib",       dir.file("sim") + "/calib.yml",
                                     "-o",  dir.file("out"), "--no-preview"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    const auto r = test::runFringe(args);
    EXPECT_NE(r.exit_code, 0) << c.expected;
    EXPECT_NE(r.err.find(c.expected), std::string::npos)
        << "wanted '" << c.expected << "' in: " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

TEST(CliLive, SigintStopsTheDemoCleanlyWithinTwoSeconds) {
  test::TempDir dir;
  const std::string out = dir.file("demo");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    dup2(devnull, 1);
    execl(FRINGE_BINARY, "fringe", "demo", "-o", out.c_str(), "--seconds", "60", "--size",
          "320x240", "--loop", "12", "--export-frames", static_cast<char*>(nullptr));
    _exit(127);
  }
  // Wait until depth frames are being written, then interrupt.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  bool writing = false;
  while (!writing && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(out, ec)) {
      if (e.path().filename().string().rfind("depth-", 0) == 0) writing = true;
    }
  }
  ASSERT_TRUE(writing);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto interrupted = std::chrono::steady_clock::now();
  kill(child, SIGINT);
  int status = 0;
  waitpid(child, &status, 0);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - interrupted).count();
  EXPECT_LT(seconds, 2.0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  const auto summary = readJson(out + "/summary.json");
  EXPECT_EQ(summary["stop_reason"], "interrupted (SIGINT)");
  EXPECT_TRUE(summary["accounts_for_every_frame"].get<bool>());
  // Every depth file under its real name is complete (temporary names are never left).
  uint64_t files = 0;
  for (const auto& e : fs::directory_iterator(out)) {
    const std::string name = e.path().filename().string();
    EXPECT_EQ(name.find(".tmp"), std::string::npos) << name;
    if (name.rfind("depth-", 0) != 0) continue;
    ++files;
    EXPECT_TRUE(io::readExr(e.path().string()).isOk()) << name;
  }
  EXPECT_EQ(files, summary["writer"]["written"].get<uint64_t>());
}

}  // namespace
}  // namespace fringe
