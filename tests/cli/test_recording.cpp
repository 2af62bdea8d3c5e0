// Recordings through the built binary: `fringe demo --record` read back by the official MCAP
// reader (PyPI mcap, installed by scripts/test-tools) with the same counts; kill -9 at seeded
// random moments (every frame made durable before the kill is recovered intact); SIGINT closes
// the file cleanly within 2 s; a full disk (a size-limited tmpfs) stops the recording cleanly
// while the pipeline keeps running. Figures are printed for the closing notes.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/select.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>
#include <set>
#include <thread>

#include "fringe/io/mcap.h"
#include "fringe/io/recording.h"
#include "fringe/io/writers.h"
#include "test_support.h"

namespace fringe {
namespace {

namespace fs = std::filesystem;

std::string testPython() {
  if (const char* p = std::getenv("FRINGE_TEST_PYTHON")) return p;
  return std::string(FRINGE_SOURCE_DIR) + "/build/test-venv/bin/python";
}

std::string runCapture(const std::string& command) {
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return out;
  char buffer[4096];
  while (std::size_t n = fread(buffer, 1, sizeof(buffer), pipe)) out.append(buffer, n);
  pclose(pipe);
  return out;
}

nlohmann::json info(const std::string& file) {
  const auto r = test::runFringe({"info", file, "--json"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return nlohmann::json::parse(r.out, nullptr, false);
}

TEST(Recording, DemoRecordingOpensInTheOfficialMcapReaderWithTheSameCounts) {
  ASSERT_TRUE(fs::exists(testPython()))
      << "run scripts/test-tools (the official MCAP reader for the tests)";
  test::TempDir dir;
  const std::string file = dir.file("take.mcap");
  const auto r =
      test::runFringe({"demo", "-o", dir.file("d"), "--seconds", "1", "--size", "320x240", "--loop",
                       "12", "--no-write", "--ring", "64", "--record", file, "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // 58: the ring holds all 60 camera frames, so a loaded machine cannot drop one upstream.
  const auto ours = info(file);
  EXPECT_TRUE(ours["closed_cleanly"].get<bool>());
  const uint64_t depth = ours["messages_per_topic"]["/fringe/depth"].get<uint64_t>();
  EXPECT_EQ(depth, 58u);
  const std::string script = dir.file("check.py");
  std::ofstream(script) << R"(import sys, json, math, struct
from collections import Counter
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory
path = sys.argv[1]
out = {}
with open(path, 'rb') as f:
    r = make_reader(f, decoder_factories=[DecoderFactory()], validate_crcs=True)
    s = r.get_summary()
    out['statistics_messages'] = s.statistics.message_count
    out['chunks'] = s.statistics.chunk_count
    counts = Counter()
    depth_ok = 0
    for schema, channel, message in r.iter_messages():
        counts[channel.topic] += 1
with open(path, 'rb') as f:
    r = make_reader(f, decoder_factories=[DecoderFactory()], validate_crcs=True)
    for schema, channel, message, ros in r.iter_decoded_messages(topics=['/fringe/depth']):
        if True:
            values = struct.unpack_from('<%df' % (ros.width * ros.height), bytes(ros.data))
            finite = [v for v in values if not math.isnan(v)]
            if ros.encoding == '32FC1' and finite and 0.5 < min(finite) and max(finite) < 1.2:
                depth_ok += 1
    info_ok = 0
    for schema, channel, message, ros in r.iter_decoded_messages(topics=['/fringe/camera_info']):
        if ros.distortion_model == 'plumb_bob' and len(ros.d) == 5 and ros.width == 320 and abs(ros.k[0] - 400.0) < 1e-9:
            info_ok += 1
    out['camera_info_ok'] = info_ok
    out['per_topic'] = counts
    out['depth_frames_in_metres'] = depth_ok
    out['attachments'] = sorted(a.name for a in r.iter_attachments())
with open(path, 'rb') as f:
    out['records_streamed'] = sum(1 for _ in StreamReader(f, validate_crcs=True).records)
print(json.dumps(out))
)";
  const std::string printed = runCapture(testPython() + " " + script + " " + file + " 2>&1");
  const auto theirs = nlohmann::json::parse(printed, nullptr, false);
  ASSERT_FALSE(theirs.is_discarded()) << printed;
  std::printf("official mcap reader: %s\n", theirs.dump().c_str());
  for (const char* topic :
       {"/fringe/depth", "/fringe/confidence", "/fringe/texture", "/fringe/events"}) {
    EXPECT_EQ(theirs["per_topic"][topic], ours["messages_per_topic"][topic]) << topic;
  }
  EXPECT_EQ(theirs["depth_frames_in_metres"].get<uint64_t>(), depth);
  EXPECT_EQ(theirs["camera_info_ok"].get<uint64_t>(), depth)
      << "CameraInfo with each frame, decoded by ROS 2's rules";
  EXPECT_EQ(theirs["chunks"].get<uint64_t>(), 2 * depth + 1)
      << "two chunks per depth frame (depth zstd, images lz4), one for the stop event";
  EXPECT_EQ(theirs["attachments"], nlohmann::json({"calibration.yml", "configuration.json"}));
  EXPECT_GT(theirs["records_streamed"].get<uint64_t>(), 3 * depth);

  // Point clouds on request: one PointCloud2 per depth frame, one point per depth pixel.
  const std::string with_points = dir.file("points.mcap");
  ASSERT_EQ(test::runFringe({"demo", "-o", dir.file("dp"), "--seconds", "0.3", "--size", "320x240",
                             "--loop", "12", "--no-write", "--record", with_points,
                             "--record-points", "--quiet"})
                .exit_code,
            0);
  const std::string points_script = dir.file("points.py");
  std::ofstream(points_script) << R"(import sys, json, math, struct
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
depth, points = {}, {}
with open(sys.argv[1], 'rb') as f:
    r = make_reader(f, decoder_factories=[DecoderFactory()], validate_crcs=True)
    for schema, channel, message, ros in r.iter_decoded_messages(topics=['/fringe/depth', '/fringe/points']):
        if channel.topic == '/fringe/depth':
            values = struct.unpack_from('<%df' % (ros.width * ros.height), bytes(ros.data))
            depth[message.sequence] = sum(1 for v in values if not math.isnan(v))
        else:
            fields = [(p.name, p.offset, p.datatype) for p in ros.fields]
            ok = fields == [('x', 0, 7), ('y', 4, 7), ('z', 8, 7), ('rgb', 12, 7)] and ros.point_step == 16
            points[message.sequence] = ros.width if ok else -1
print(json.dumps({'frames': len(depth), 'matching': sum(1 for k in depth if points.get(k) == depth[k])}))
)";
  const auto point_check = nlohmann::json::parse(
      runCapture(testPython() + " " + points_script + " " + with_points), nullptr, false);
  ASSERT_FALSE(point_check.is_discarded());
  EXPECT_GT(point_check["frames"].get<int>(), 10);
  EXPECT_EQ(point_check["matching"], point_check["frames"]) << point_check.dump();

  // Export: a recording made offline by `fringe run` (which also writes every depth frame as
  // EXR, nothing dropped) exports to the same depth in mm; cloud and mesh come out of the
  // recording's own calibration.
  const std::string sim = dir.file("sim"), run = dir.file("run"),
                    offline = dir.file("offline.mcap");
  ASSERT_EQ(test::runFringe({"simulate", "--method", "geometric", "--period", "120", "--frames",
                             "9", "--scene", "plane at=0,0,1000 rot=5,-8,0", "-o", sim})
                .exit_code,
            0);
  ASSERT_EQ(test::runFringe({"run", "--source", "images:" + sim, "--calib", sim + "/calib.yml",
                             "--method", "geometric", "--period", "120", "--z-min", "900", "--z-max", "1100", "-o", run,
                             "--record", offline, "--quiet"})
                .exit_code,
            0);
  ASSERT_EQ(
      test::runFringe({"export", offline, "--to", "exr", "--range", "3:7", "-o", dir.file("exr")})
          .exit_code,
      0);
  uint64_t exported = 0;
  for (const auto& e : fs::directory_iterator(dir.file("exr"))) {
    ++exported;
    const std::string name = e.path().filename().string();
    auto a = io::readExr(e.path().string());
    auto b = io::readExr(run + "/" + name);
    ASSERT_TRUE(a.isOk() && b.isOk()) << name;
    const auto& za = a->channels[0].second;
    std::vector<float> zb;
    for (const auto& [n, v] : b->channels) {
      if (n == "Z") zb = v;
    }
    ASSERT_EQ(za.size(), zb.size());
    for (std::size_t i = 0; i < za.size(); ++i) {
      if (std::isnan(zb[i])) {
        ASSERT_TRUE(std::isnan(za[i])) << name << " " << i;
      } else {
        ASSERT_NEAR(za[i], zb[i], 1e-3f) << name << " " << i;
      }
    }
  }
  EXPECT_EQ(exported, 5u);
  for (const char* format : {"png16", "ply", "obj"}) {
    const auto e = test::runFringe(
        {"export", offline, "--to", format, "--range", "5:6", "-o", dir.file(format)});
    EXPECT_EQ(e.exit_code, 0) << e.err;
    EXPECT_NE(e.out.find("exported 2 depth frames"), std::string::npos) << e.out;
  }
  const auto none = test::runFringe({"export", file, "--range", "900:901", "-o", dir.file("none")});
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.err.find("no depth frames"), std::string::npos) << none.err;
}

struct Child {
  pid_t pid = -1;
  int out_fd = -1;
};

Child startDemo(const std::vector<std::string>& args) {
  int fds[2];
  EXPECT_EQ(pipe(fds), 0);
  Child c;
  c.pid = fork();
  if (c.pid == 0) {
    dup2(fds[1], 1);
    close(fds[0]);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>("fringe"));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(FRINGE_BINARY, argv.data());
    _exit(127);
  }
  close(fds[1]);
  c.out_fd = fds[0];
  return c;
}

// Reads the child's stdout until `until` passes; returns everything read.
std::string readFor(int fd, std::chrono::steady_clock::time_point until,
                    const std::string& stop_at = "") {
  std::string text;
  while (std::chrono::steady_clock::now() < until) {
    fd_set set;
    FD_ZERO(&set);
    FD_SET(fd, &set);
    timeval tv{0, 20000};
    if (select(fd + 1, &set, nullptr, nullptr, &tv) > 0) {
      char buffer[4096];
      const ssize_t n = read(fd, buffer, sizeof(buffer));
      if (n <= 0) break;
      text.append(buffer, std::size_t(n));
      if (!stop_at.empty() && text.find(stop_at) != std::string::npos) break;
    }
  }
  return text;
}

// Frames the pipeline lost before the recorder saw them (a summary.json's "dropped" counts).
uint64_t upstreamLosses(const nlohmann::json& summary) {
  uint64_t losses = 0;
  for (const auto& [reason, count] : summary["dropped"].items()) losses += count.get<uint64_t>();
  return losses;
}

uint64_t lastDurable(const std::string& text) {
  static const std::regex durable("durable ([0-9]+)");
  uint64_t last = 0;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), durable);
       it != std::sregex_iterator(); ++it) {
    last = std::stoull((*it)[1].str());
  }
  return last;
}

TEST(Recording, KillNineAtRandomMomentsLosesNothingThatWasDurable) {
  // CI: 20 kills; FRINGE_LONG=1: 100.
  const int runs = std::getenv("FRINGE_LONG") ? 100 : 20;
  std::mt19937 rng(20261213);
  std::uniform_int_distribution<int> delay_ms(200, 2200);
  test::TempDir dir;
  uint64_t total_durable = 0, total_recovered = 0;
  for (int run = 0; run < runs; ++run) {
    SCOPED_TRACE(run);
    const std::string file = dir.file("kill-" + std::to_string(run) + ".mcap");
    Child c = startDemo({"demo", "-o", dir.file("d"), "--seconds", "60", "--size", "320x240",
                         "--loop", "12", "--no-write", "--record", file});
    const std::string started =
        readFor(c.out_fd, std::chrono::steady_clock::now() + std::chrono::seconds(30), "ready in");
    ASSERT_NE(started.find("ready in"), std::string::npos) << started;
    const std::string more = readFor(
        c.out_fd, std::chrono::steady_clock::now() + std::chrono::milliseconds(delay_ms(rng)));
    kill(c.pid, SIGKILL);
    int status = 0;
    waitpid(c.pid, &status, 0);
    close(c.out_fd);
    const uint64_t durable = lastDurable(started + more);
    const auto recovered = test::runFringe({"recover", file, "-o", file + ".fixed"});
    ASSERT_EQ(recovered.exit_code, 0) << recovered.err;
    auto contents = io::mcap::read(file + ".fixed");
    ASSERT_TRUE(contents.isOk()) << contents.status().message();
    uint64_t depth = 0;
    uint32_t previous = 0;
    for (const auto& m : contents->messages) {
      if (contents->channels.at(m.channel).topic != "/fringe/depth") continue;
      if (depth > 0) {
        EXPECT_GT(m.sequence, previous);
      }
      previous = m.sequence;
      ++depth;
    }
    EXPECT_GE(depth, durable) << "frames reported durable before the kill must all come back";
    EXPECT_EQ(contents->report.chunks_bad_crc, 0u);
    total_durable += durable;
    total_recovered += depth;
  }
  std::printf(
      "kill -9: %d runs, %llu frames reported durable before the kills, %llu recovered, 0 lost\n",
      runs, static_cast<unsigned long long>(total_durable),
      static_cast<unsigned long long>(total_recovered));
}

TEST(Recording, SigintClosesTheRecordingCleanlyWithinTwoSeconds) {
  test::TempDir dir;
  double slowest = 0;
  uint64_t frames = 0;
  const int runs = std::getenv("FRINGE_LONG") ? 20 : 5;
  for (int run = 0; run < runs; ++run) {
    SCOPED_TRACE(run);
    const std::string file = dir.file("int-" + std::to_string(run) + ".mcap");
    Child c = startDemo({"demo", "-o", dir.file("d"), "--seconds", "60", "--size", "320x240",
                         "--loop", "12", "--no-write", "--record", file});
    const std::string started =
        readFor(c.out_fd, std::chrono::steady_clock::now() + std::chrono::seconds(30), "ready in");
    ASSERT_NE(started.find("ready in"), std::string::npos);
    readFor(c.out_fd,
            std::chrono::steady_clock::now() + std::chrono::milliseconds(400 + 150 * run));
    const auto t0 = std::chrono::steady_clock::now();
    kill(c.pid, SIGINT);
    std::thread drain([fd = c.out_fd] {
      readFor(fd, std::chrono::steady_clock::now() + std::chrono::seconds(10));
    });
    int status = 0;
    waitpid(c.pid, &status, 0);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    drain.join();
    close(c.out_fd);
    EXPECT_LT(seconds, 2.0);
    EXPECT_EQ(WEXITSTATUS(status), 130);
    const auto i = info(file);
    EXPECT_TRUE(i["closed_cleanly"].get<bool>());
    EXPECT_EQ(i["stop_reason"], "interrupted (SIGINT)");
    EXPECT_GT(i["messages_per_topic"]["/fringe/depth"].get<uint64_t>(), 0u);
    slowest = std::max(slowest, seconds);
    frames += i["messages_per_topic"]["/fringe/depth"].get<uint64_t>();
  }
  std::printf(
      "SIGINT: %d runs, every file closed cleanly, slowest close %.2f s, %llu depth "
      "frames recorded in all\n",
      runs, slowest, static_cast<unsigned long long>(frames));
}

TEST(Recording, ASlowDiskDropsFramesWithCountsAndEventsExactly) {
  // The recorder's disk made 4x too slow (60 ms a frame at 60 fps): it must drop, count the
  // drops, record them as events, and account for every depth frame exactly.
  test::TempDir dir;
  const std::string file = dir.file("slow.mcap");
  const auto r = test::runFringe({"demo", "-o", dir.file("d"), "--seconds", "1.5", "--size",
                                  "320x240", "--loop", "12", "--no-write", "--record", file,
                                  "--record-throttle-ms", "60", "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto summary =
      nlohmann::json::parse(std::ifstream(dir.file("d") + "/summary.json"), nullptr, false);
  const uint64_t delivered = summary["depth_frames_out"].get<uint64_t>();
  const uint64_t recorded = summary["recorder"]["recorded"].get<uint64_t>();
  const uint64_t dropped = summary["recorder"]["dropped_queue_full"].get<uint64_t>();
  EXPECT_GT(dropped, 0u);
  EXPECT_EQ(recorded + dropped, delivered)
      << "frames seen = frames written + frames recorded as dropped";
  const auto i = info(file);
  EXPECT_TRUE(i["closed_cleanly"].get<bool>());
  EXPECT_EQ(i["messages_per_topic"]["/fringe/depth"].get<uint64_t>(), recorded);
  EXPECT_EQ(i["recorder_dropped"].get<uint64_t>(), dropped)
      << "the drops are in the events channel";
  EXPECT_GT(i["gaps"]["events"].get<uint64_t>(), 0u) << "with the camera frame numbers missing";
  // Exactly, by sequence number: every depth frame the pipeline delivered (camera frames
  // 2..N, the first two filled the window) is either in the file or inside a recorder_drop
  // event's range, never both, never neither.
  auto contents = io::mcap::read(file);
  ASSERT_TRUE(contents.isOk());
  std::set<uint64_t> in_file, in_drop_events;
  for (const auto& m : contents->messages) {
    const std::string topic = io::topicOf(*contents, m.channel);
    if (topic == "/fringe/depth") in_file.insert(m.sequence);
    if (topic != "/fringe/events") continue;
    const auto e = nlohmann::json::parse(m.data.begin(), m.data.end());
    if (e["kind"] != "recorder_drop") continue;
    for (uint64_t q = e["first_sequence"]; q <= e["last_sequence"].get<uint64_t>(); ++q)
      EXPECT_TRUE(in_drop_events.insert(q).second) << "sequence " << q << " dropped twice";
  }
  EXPECT_EQ(in_drop_events.size(), dropped);
  for (uint64_t q : in_file) EXPECT_EQ(in_drop_events.count(q), 0u) << "camera frame " << q;
  // With the counts above (file + drop events = delivered, disjoint) every delivered frame is
  // accounted for once. When the pipeline lost nothing upstream of the recorder (a loaded
  // machine, e.g. a sanitizer build beside other tests, may drop at the ring, with counts),
  // the delivered frames are exactly camera frames 2..N: check them one by one.
  if (upstreamLosses(summary) == 0) {
    for (uint64_t q = 2; q < 2 + delivered; ++q)
      EXPECT_NE(in_file.count(q), in_drop_events.count(q)) << "camera frame " << q;
  }
  std::printf(
      "slow disk (60 ms/frame): %llu depth frames, %llu recorded, %llu dropped and recorded as "
      "events\n",
      static_cast<unsigned long long>(delivered), static_cast<unsigned long long>(recorded),
      static_cast<unsigned long long>(dropped));
}

TEST(Recording, AFullDiskStopsTheRecordingCleanlyAndThePipelineCarriesOn) {
  ASSERT_EQ(geteuid(), 0u)
      << "the disk-full test mounts a size-limited tmpfs (root is available in CI)";
  test::TempDir dir;
  const std::string mnt = dir.file("small");
  fs::create_directories(mnt);
  ASSERT_EQ(mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=2m"), 0) << std::strerror(errno);
  const std::string file = mnt + "/take.mcap";
  const auto r =
      test::runFringe({"demo", "-o", dir.file("d"), "--seconds", "1.5", "--size", "320x240",
                       "--loop", "12", "--no-write", "--record", file, "--quiet"});
  const auto summary =
      nlohmann::json::parse(std::ifstream(dir.file("d") + "/summary.json"), nullptr, false);
  EXPECT_EQ(r.exit_code, 1) << "a recording that stopped early is a failure the caller must see";
  EXPECT_NE(r.err.find("recording stopped: disk full"), std::string::npos) << r.err << r.out;
  ASSERT_FALSE(summary.is_discarded());
  EXPECT_TRUE(summary["accounts_for_every_frame"].get<bool>());
  EXPECT_EQ(summary["frames_in"].get<uint64_t>(), 90u) << "the pipeline carried on";
  const uint64_t delivered = summary["depth_frames_out"].get<uint64_t>();
  // 88 unless the machine was loaded enough to drop frames before the recorder (counted).
  if (upstreamLosses(summary) == 0) {
    EXPECT_EQ(delivered, 88u);
  }
  const uint64_t recorded = summary["recorder"]["recorded"].get<uint64_t>();
  const uint64_t lost = summary["recorder"]["not_recorded_after_error"].get<uint64_t>();
  EXPECT_GT(recorded, 0u);
  EXPECT_EQ(recorded + lost + summary["recorder"]["dropped_queue_full"].get<uint64_t>(), delivered);
  // Readable as it is, and recoverable to a clean file elsewhere.
  auto contents = io::mcap::read(file);
  ASSERT_TRUE(contents.isOk());
  uint64_t depth = 0;
  for (const auto& m : contents->messages)
    depth += contents->channels.at(m.channel).topic == "/fringe/depth";
  EXPECT_EQ(depth, recorded) << "every frame recorded before the disk filled is in the file";
  EXPECT_TRUE(contents->report.has_footer && contents->report.used_index)
      << "closed with its index: the space kept back took the summary";
  EXPECT_NE(r.err.find("the file is closed and complete up to there"), std::string::npos) << r.err;
  EXPECT_TRUE(summary["recorder"]["closed_cleanly"].get<bool>());
  const auto recovered = test::runFringe({"recover", file, "-o", dir.file("fixed.mcap")});
  EXPECT_EQ(recovered.exit_code, 0) << recovered.err;
  std::printf(
      "disk full (2 MB tmpfs): %llu depth frames recorded, %llu in the closed file, %llu not "
      "recorded after the error, pipeline delivered %llu\n",
      static_cast<unsigned long long>(recorded), static_cast<unsigned long long>(depth),
      static_cast<unsigned long long>(lost), static_cast<unsigned long long>(delivered));
  umount2(mnt.c_str(), MNT_DETACH);
}

TEST(Recording, RawFramesSixteenBitDepthAndSegmentsOpenInTheOfficialReaderAndDecodeAgain) {
  ASSERT_TRUE(fs::exists(testPython()))
      << "run scripts/test-tools (the official MCAP reader for the tests)";
  test::TempDir dir;
  // A take with its raw fringe frames, through `fringe record`. The ring holds all 60 frames:
  // on a loaded machine (a sanitizer build beside other tests) the decoder may fall behind,
  // and this test is about what the recorder keeps, not about drops (counted elsewhere).
  const std::string take = dir.file("take.mcap");
  auto r = test::runFringe({"record", take, "--seconds", "1", "--size", "320x240", "--loop", "12",
                            "--record-raw", "--ring", "64", "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  auto original = io::mcap::read(take);
  ASSERT_TRUE(original.isOk());
  std::map<uint64_t, std::vector<uint8_t>> depth_a;
  uint64_t raw = 0;
  for (const auto& m : original->messages) {
    const std::string topic = io::topicOf(*original, m.channel);
    if (topic == "/fringe/depth") depth_a[m.sequence] = m.data;
    raw += topic == "/fringe/raw";
  }
  EXPECT_EQ(raw, 60u) << "every camera frame, the two that only filled the window too";
  EXPECT_EQ(depth_a.size(), 58u);

  // Decoded again from the raw frames with the recording's own calibration and settings:
  // the same depth, bit for bit.
  const std::string again = dir.file("again.mcap");
  r = test::runFringe({"run", "--source", "recording:" + take, "-o", dir.file("run"), "--no-write",
                       "--ring", "64", "--record", again, "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  auto redecoded = io::mcap::read(again);
  ASSERT_TRUE(redecoded.isOk());
  uint64_t identical = 0;
  for (const auto& m : redecoded->messages) {
    if (io::topicOf(*redecoded, m.channel) != "/fringe/depth") continue;
    identical += depth_a.count(m.sequence) && depth_a[m.sequence] == m.data;
  }
  EXPECT_EQ(identical, depth_a.size()) << "re-decoding the raw frames reproduces the take";

  // Played through the recorder again as 16-bit depth (0.1 mm) in 1 MB segments.
  const std::string u16 = dir.file("u16.mcap");
  r = test::runFringe({"play", take, "--fast", "--record", u16, "--record-depth", "u16",
                       "--record-depth-scale", "0.1", "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  auto sixteen = io::mcap::read(u16);
  ASSERT_TRUE(sixteen.isOk());
  double worst = 0;
  uint64_t compared = 0, nan_mismatch = 0;
  for (const auto& m : sixteen->messages) {
    if (io::topicOf(*sixteen, m.channel) != "/fringe/depth") continue;
    io::ImageMessage a, b;
    ASSERT_TRUE(io::parseImage(m.data, b));
    ASSERT_TRUE(io::parseImage(depth_a[m.sequence], a));
    EXPECT_EQ(b.encoding, "16UC1");
    Image<float> za, zb;
    for (const auto& [id, ch] : original->channels) {
      if (ch.topic == "/fringe/depth") {
        ASSERT_TRUE(io::depthMillimetres(a, ch, za).isOk());
      }
    }
    ASSERT_TRUE(io::depthMillimetres(b, sixteen->channels.at(m.channel), zb).isOk());
    for (std::size_t i = 0; i < za.pixelCount(); ++i) {
      if (std::isnan(za.data()[i]) != std::isnan(zb.data()[i])) {
        ++nan_mismatch;
        continue;
      }
      if (!std::isnan(za.data()[i]))
        worst = std::max(worst, double(std::fabs(za.data()[i] - zb.data()[i])));
    }
    ++compared;
  }
  EXPECT_EQ(compared, 58u);
  EXPECT_EQ(nan_mismatch, 0u);
  EXPECT_LE(worst, 0.05 + 1e-3) << "rounded to the nearest 0.1 mm";

  // Segments: 1 MB files, each complete on its own, together every frame exactly once; the
  // official reader agrees and decodes 16UC1 depth by ROS 2's rules.
  const std::string segmented = dir.file("seg.mcap");
  r = test::runFringe({"record", segmented, "--seconds", "1", "--size", "320x240", "--loop", "12",
                       "--record-raw", "--record-depth", "u16", "--record-segment-mb", "1",
                       "--ring", "64", "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  std::vector<std::string> segments;
  for (int k = 0; fs::exists(dir.file("seg_" + std::to_string(k) + ".mcap")); ++k)
    segments.push_back(dir.file("seg_" + std::to_string(k) + ".mcap"));
  ASSERT_GE(segments.size(), 3u);
  const std::string script = dir.file("segments.py");
  std::ofstream(script) << R"(import sys, json
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
out = {'depth': [], 'raw': 0, 'attachments': [], 'u16': 0}
for path in sys.argv[1:]:
    with open(path, 'rb') as f:
        r = make_reader(f, decoder_factories=[DecoderFactory()], validate_crcs=True)
        out['attachments'].append(sorted(a.name for a in r.iter_attachments()))
        for schema, channel, message, ros in r.iter_decoded_messages(topics=['/fringe/depth', '/fringe/raw']):
            if channel.topic == '/fringe/raw':
                out['raw'] += 1
            else:
                out['depth'].append(message.sequence)
                out['u16'] += ros.encoding == '16UC1' and len(ros.data) == 2 * ros.width * ros.height
print(json.dumps(out))
)";
  std::string command = testPython() + " " + script;
  for (const auto& f : segments) command += " " + f;
  const std::string printed = runCapture(command + " 2>&1");
  const auto theirs = nlohmann::json::parse(printed, nullptr, false);
  ASSERT_FALSE(theirs.is_discarded()) << printed;
  std::vector<uint64_t> sequences = theirs["depth"].get<std::vector<uint64_t>>();
  EXPECT_EQ(sequences.size(), 58u);
  for (std::size_t k = 0; k < sequences.size(); ++k) EXPECT_EQ(sequences[k], k + 2);
  EXPECT_EQ(theirs["raw"].get<uint64_t>(), 60u);
  EXPECT_EQ(theirs["u16"].get<uint64_t>(), 58u);
  for (const auto& a : theirs["attachments"])
    EXPECT_EQ(a, nlohmann::json({"calibration.yml", "configuration.json"})) << "every segment";
  std::printf(
      "raw frames: 60 recorded, 58 depth frames re-decoded bit-identical; 16-bit depth within "
      "%.3f mm; %zu segments of 1 MB read by the official reader, every frame once\n",
      worst, segments.size());
}

TEST(Recording, BadInputGetsOneClearLine) {
  test::TempDir dir;
  std::ofstream(dir.file("not.mcap")) << "this is not a recording";
  struct Case {
    std::vector<std::string> args;
    int code;
    const char* says;
  };
  const std::string take = dir.file("take.mcap");
  ASSERT_EQ(test::runFringe(
                {"record", take, "--seconds", "0.2", "--size", "160x120", "--loop", "6", "--quiet"})
                .exit_code,
            0);
  const std::vector<Case> cases = {
      {{"info", dir.file("not.mcap")}, 2, "not an MCAP file"},
      {{"info", dir.file("missing.mcap")}, 2, "missing.mcap"},
      {{"recover", dir.file("missing.mcap")}, 2, "missing.mcap"},
      {{"play", dir.file("not.mcap")}, 2, "not an MCAP file"},
      {{"export", take, "--to", "tiff", "-o", dir.file("x")}, 2, "--to"},
      {{"export", take, "--to", "exr", "-o", dir.file("x"), "--range", "9:3"}, 2, "LAST"},
      {{"run", "--source", "recording:" + take, "-o", dir.file("r")}, 2, "--record-raw"},
      {{"demo", "-o", dir.file("d"), "--record", dir.file("a.mcap"), "--record-compression",
        "brotli"},
       2,
       "--record-compression"},
      {{"record", take, "--record-segment-mb", "0.1"}, 2, "segments must be at least 1 MB"},
      {{"record"}, 2, "Usage"},
  };
  for (const Case& c : cases) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = test::runFringe(c.args);
    // A bad option is refused before any work (the rig renders for seconds, minutes under
    // ASan, before the first frame).
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10.0)
        << "refused at once: " << c.args.front();
    std::string joined;
    for (const auto& a : c.args) joined += a + " ";
    EXPECT_EQ(r.exit_code, c.code) << joined << "\n" << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << joined << "\n" << r.err;
    const std::string first_line = r.err.substr(0, r.err.find('\n'));
    EXPECT_LE(std::count(r.err.begin(), r.err.end(), '\n'), c.args.size() == 1 ? 20 : 1)
        << "one line: " << r.err;
    (void)first_line;
  }
}

}  // namespace
}  // namespace fringe
