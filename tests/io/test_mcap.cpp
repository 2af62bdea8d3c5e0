// The MCAP writer and reader: round trip through the index and through a linear scan, and
// damage of every kind — the file cut at every byte, zero and garbage tails, bit flips inside
// chunks — never crashes the reader and never returns data that was not written.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <functional>
#include <random>
#include <thread>

#include "fringe/io/depth_recorder.h"
#include "fringe/io/mcap.h"
#include "fringe/io/recording.h"
#include "test_support.h"

namespace fringe::io::mcap {
namespace {

std::vector<uint8_t> readAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)),
                              std::istreambuf_iterator<char>());
}

// Frame f's payload: its number repeated, so any mix-up or corruption shows.
std::vector<uint8_t> payload(int frame, int channel) {
  std::vector<uint8_t> p(std::size_t(40 + 7 * frame + channel), uint8_t(frame * 3 + channel));
  p[0] = uint8_t(frame);
  return p;
}

std::string writeSample(const test::TempDir& dir, Compression compression, int frames,
                        bool close = true, std::shared_ptr<FileOps> ops = nullptr) {
  const std::string path = dir.file(std::string("sample-") + toString(compression) + ".mcap");
  WriterOptions o;
  o.compression = compression;
  o.preallocate = ops != nullptr;  // the fault tests see fallocate calls too
  o.preallocate_bytes = 4096;
  o.file_ops = std::move(ops);
  auto w = Writer::create(path, o);
  EXPECT_TRUE(w.isOk()) << w.status().message();
  const uint16_t schema = (*w)->addSchema("sensor_msgs/msg/Image", "ros2msg", "uint8[] data");
  const uint16_t a = (*w)->addChannel("/a", "cdr", schema, {{"k", "v"}});
  const uint16_t b = (*w)->addChannel("/b", "cdr", schema);
  EXPECT_TRUE(
      (*w)->addAttachment("calibration.yml", "application/x-yaml", 0, "camera_width: 4\n").isOk());
  EXPECT_TRUE((*w)->addMetadata("fringe", {{"unit", "m"}}).isOk());
  for (int f = 0; f < frames; ++f) {
    for (uint16_t c : {a, b}) {
      const auto p = payload(f, c);
      (*w)->addMessage(c, uint32_t(f), uint64_t(1000 + f), uint64_t(1000 + f), p.data(), p.size());
    }
    EXPECT_TRUE((*w)->flushChunk().isOk());
  }
  if (close) {
    EXPECT_TRUE((*w)->close().isOk());
  }
  return path;
}

// The messages must be a prefix of what was written, each intact, in order.
void expectIntactPrefix(const Contents& c, int frames) {
  ASSERT_LE(c.messages.size(), std::size_t(2 * frames));
  ASSERT_EQ(c.messages.size() % 2, 0u) << "a chunk is all or nothing";
  for (std::size_t i = 0; i < c.messages.size(); ++i) {
    const Message& m = c.messages[i];
    const int frame = int(i / 2);
    ASSERT_EQ(m.sequence, uint32_t(frame));
    ASSERT_EQ(m.data, payload(frame, m.channel)) << "message " << i;
  }
}

TEST(Mcap, RoundTripThroughTheIndexAndALinearScan) {
  test::TempDir dir;
  for (Compression compression : {Compression::kNone, Compression::kZstd, Compression::kLz4}) {
    const std::string path = writeSample(dir, compression, 12);
    for (ReadMode mode : {ReadMode::kIndexed, ReadMode::kLinear}) {
      auto c = read(path, mode);
      ASSERT_TRUE(c.isOk()) << c.status().message();
      EXPECT_EQ(c->messages.size(), 24u);
      expectIntactPrefix(*c, 12);
      EXPECT_EQ(c->report.used_index, mode == ReadMode::kIndexed);
      EXPECT_TRUE(c->report.has_footer);
      EXPECT_EQ(c->report.chunks_ok, 12u);
      EXPECT_EQ(c->channels.at(1).topic, "/a");
      EXPECT_EQ(c->channels.at(1).metadata.at("k"), "v");
      ASSERT_EQ(c->attachments.size(), 1u);
      EXPECT_EQ(c->attachments[0].second, "camera_width: 4\n");
      ASSERT_EQ(c->metadata.size(), 1u);
      EXPECT_EQ(c->profile, "ros2");
    }
  }
}

class McapDamage : public ::testing::TestWithParam<Compression> {};
INSTANTIATE_TEST_SUITE_P(Compressions, McapDamage,
                         ::testing::Values(Compression::kZstd, Compression::kLz4),
                         [](const auto& param_info) {
                           return std::string(toString(param_info.param));
                         });

TEST_P(McapDamage, AFileCutAtAnyByteKeepsExactlyTheWholeChunksBeforeTheCut) {
  test::TempDir dir;
  const std::string path = writeSample(dir, GetParam(), 6);
  const std::vector<uint8_t> whole = readAll(path);
  uint64_t readable = 0, refused = 0;
  std::size_t previous = 0;
  for (std::size_t cut = 0; cut <= whole.size(); ++cut) {
    const std::vector<uint8_t> part(whole.begin(), whole.begin() + std::ptrdiff_t(cut));
    auto c = readBuffer(part);
    if (!c.isOk()) {
      ++refused;
      EXPECT_LT(cut, 8u) << "only a file without the magic is refused outright";
      continue;
    }
    ++readable;
    expectIntactPrefix(*c, 6);
    EXPECT_GE(c->messages.size(), previous) << "a longer prefix never yields fewer frames";
    previous = c->messages.size();
  }
  std::printf("truncation (%s): %zu cut points, %llu read, %llu refused (no magic)\n",
              toString(GetParam()), whole.size() + 1, static_cast<unsigned long long>(readable),
              static_cast<unsigned long long>(refused));
  EXPECT_EQ(previous, 12u);
}

TEST_P(McapDamage, ZeroAndGarbageTailsAndBitFlipsAreReportedNeverReturned) {
  test::TempDir dir;
  const std::string path = writeSample(dir, GetParam(), 6, false);  // not closed: a crash
  const std::vector<uint8_t> base = readAll(path);
  std::mt19937 rng(42);
  for (int tail = 0; tail < 2; ++tail) {
    std::vector<uint8_t> damaged = base;
    for (int i = 0; i < 5000; ++i) damaged.push_back(tail == 0 ? 0 : uint8_t(rng()));
    auto c = readBuffer(damaged);
    ASSERT_TRUE(c.isOk());
    expectIntactPrefix(*c, 6);
    EXPECT_EQ(c->messages.size(), 12u) << (tail == 0 ? "zero tail" : "garbage tail");
  }
  // Flip one bit at a time across the file: every chunk that comes back is intact, and a
  // flip inside a chunk's compressed data is caught by zstd or the CRC.
  uint64_t flips = 0, bad_chunks = 0;
  for (std::size_t at = 8; at < base.size(); at += 7) {
    std::vector<uint8_t> damaged = base;
    damaged[at] ^= uint8_t(1u << (at % 8));
    auto c = readBuffer(damaged, ReadMode::kLinear);
    ++flips;
    if (!c.isOk()) continue;
    bad_chunks += c->report.chunks_bad_crc;
    for (const Message& m : c->messages) {
      if (m.sequence >= 6 || (m.channel != 1 && m.channel != 2)) {
        ADD_FAILURE() << "a flip at byte " << at << " produced a message that was never written";
        continue;
      }
      EXPECT_EQ(m.data, payload(int(m.sequence), m.channel)) << "flip at byte " << at;
    }
  }
  std::printf(
      "bit flips (%s): %llu tried, %llu chunks rejected by CRC or decompression, 0 wrong "
      "messages returned\n",
      toString(GetParam()), static_cast<unsigned long long>(flips),
      static_cast<unsigned long long>(bad_chunks));
  EXPECT_GT(bad_chunks, 0u);
}

// The disk's failures, injected at the system-call boundary: what a full disk, a failing
// disk and a signal-interrupted write do to the writer.
class FaultyDisk : public FileOps {
 public:
  enum class Fault { kNone, kEioAtByte, kEnospcAtByte, kShortWrites, kSyncFails, kSlowSync };
  FaultyDisk(Fault fault, uint64_t at) : fault_(fault), at_(at) {}
  long pwrite(int fd, const void* data, std::size_t size, uint64_t offset) override {
    ++writes;
    if ((fault_ == Fault::kEioAtByte || fault_ == Fault::kEnospcAtByte) && offset + size > at_) {
      if (offset < at_)
        size = std::size_t(at_ - offset);  // the part before the fault lands
      else {
        errno = fault_ == Fault::kEioAtByte ? EIO : ENOSPC;
        return -1;
      }
    }
    if (fault_ == Fault::kShortWrites && size > 1) size = 1 + size / 3;
    return FileOps::pwrite(fd, data, size, offset);
  }
  int fdatasync(int fd) override {
    if (fault_ == Fault::kSyncFails && ++syncs > 2) {
      errno = EIO;
      return -1;
    }
    if (fault_ == Fault::kSlowSync) {
      ++syncs;
      std::this_thread::sleep_for(std::chrono::milliseconds(at_));  // a disk taking its time
    }
    return FileOps::fdatasync(fd);
  }
  int fallocate(int fd, uint64_t offset, uint64_t length) override {
    if (fault_ == Fault::kEnospcAtByte && offset + length > at_) return ENOSPC;
    return FileOps::fallocate(fd, offset, length);
  }
  uint64_t writes = 0;
  std::atomic<int> syncs{0};  // counted on the recorder's sync thread

 private:
  Fault fault_;
  uint64_t at_;
};

TEST(Mcap, ShortWritesAreCompletedAndTheFileIsWhole) {
  test::TempDir dir;
  auto disk = std::make_shared<FaultyDisk>(FaultyDisk::Fault::kShortWrites, 0);
  const std::string path = writeSample(dir, Compression::kLz4, 8, true, disk);
  auto c = read(path);
  ASSERT_TRUE(c.isOk()) << c.status().message();
  EXPECT_TRUE(c->report.has_footer && c->report.used_index);
  expectIntactPrefix(*c, 8);
  EXPECT_EQ(c->messages.size(), 16u);
  std::printf("short writes: %llu write calls for one file, read back whole\n",
              static_cast<unsigned long long>(disk->writes));
}

TEST(Mcap, EioAndEnospcStopTheWriterAndLeaveEveryWholeChunkReadable) {
  test::TempDir dir;
  const std::string path = dir.file("fault.mcap");
  // Six frames and a close through `ops`; returns the first error and the frames written.
  auto record = [&](std::shared_ptr<FileOps> ops, int& written, bool preallocate = false) {
    WriterOptions o;
    o.preallocate = preallocate;  // off: a filesystem without fallocate, the write fails
    o.preallocate_bytes = 512;
    o.file_ops = std::move(ops);
    auto w = Writer::create(path, o);
    if (!w) return w.status();
    const uint16_t schema = (*w)->addSchema("sensor_msgs/msg/Image", "ros2msg", "uint8[] data");
    const uint16_t a = (*w)->addChannel("/a", "cdr", schema, {{"k", "v"}});
    const uint16_t b = (*w)->addChannel("/b", "cdr", schema);
    Status failed = (*w)->addAttachment("calibration.yml", "application/x-yaml", 0, "x: 1\n");
    written = 0;
    for (int f = 0; f < 6 && failed.isOk(); ++f) {
      for (uint16_t ch : {a, b}) {
        const auto p = payload(f, ch);
        (*w)->addMessage(ch, uint32_t(f), uint64_t(1000 + f), uint64_t(1000 + f), p.data(),
                         p.size());
      }
      failed = (*w)->flushChunk();
      if (failed.isOk()) ++written;
    }
    return failed.isOk() ? (*w)->close() : failed;
  };
  int written = 0;
  ASSERT_TRUE(record(std::make_shared<FileOps>(), written).isOk());
  const uint64_t size = readAll(path).size();
  // Fail at many byte positions: wherever the disk gives up, the writer reports it, and the
  // file keeps every chunk that was completely written before the failure.
  uint64_t tried = 0, frames_kept = 0;
  for (FaultyDisk::Fault fault :
       {FaultyDisk::Fault::kEioAtByte, FaultyDisk::Fault::kEnospcAtByte}) {
    for (uint64_t at = 9; at < size; at += 37) {
      const Status failed = record(std::make_shared<FaultyDisk>(fault, at), written);
      ASSERT_FALSE(failed.isOk()) << "a fault at byte " << at << " of " << size
                                  << " went unreported";
      const std::string expected =
          fault == FaultyDisk::Fault::kEioAtByte ? "Input/output error" : "disk full";
      EXPECT_NE(failed.message().find(expected), std::string::npos) << failed.message();
      auto c = read(path, ReadMode::kLinear);
      if (at < 8 + 9) continue;  // the header itself was not written: nothing to read
      ASSERT_TRUE(c.isOk()) << "fault at byte " << at << ": " << c.status().message();
      expectIntactPrefix(*c, 6);
      // Every chunk the writer finished is there; so may be the chunk whose message index
      // the fault interrupted (the chunk itself was whole).
      EXPECT_GE(c->messages.size(), std::size_t(2 * written)) << "fault at byte " << at;
      EXPECT_LE(c->messages.size(), std::size_t(2 * written + 2)) << "fault at byte " << at;
      ++tried;
      frames_kept += c->messages.size() / 2;
    }
  }
  // With preallocation, a disk that fills up is seen before the data runs out, and the
  // space kept back lets close() write the index: a full disk still leaves a closed file.
  for (uint64_t free_bytes : {uint64_t(70000), uint64_t(90000), uint64_t(200000)}) {
    auto disk = std::make_shared<FaultyDisk>(FaultyDisk::Fault::kEnospcAtByte, free_bytes);
    WriterOptions o;
    o.preallocate_bytes = 8192;
    o.file_ops = disk;
    auto w = Writer::create(path, o);
    ASSERT_TRUE(w.isOk()) << w.status().message();
    const uint16_t schema = (*w)->addSchema("sensor_msgs/msg/Image", "ros2msg", "uint8[] data");
    const uint16_t a = (*w)->addChannel("/a", "cdr", schema);
    const std::vector<uint8_t> big(3000, 7);
    Status failed;
    int frames = 0;
    for (; frames < 1000; ++frames) {
      (*w)->addMessage(a, uint32_t(frames), uint64_t(frames), uint64_t(frames), big.data(),
                       big.size());
      failed = (*w)->flushChunk(Compression::kNone);
      if (!failed.isOk()) break;
    }
    ASSERT_FALSE(failed.isOk());
    EXPECT_NE(failed.message().find("disk full"), std::string::npos) << failed.message();
    ASSERT_TRUE((*w)->close().isOk()) << "the reserve holds the summary";
    auto c = read(path);
    ASSERT_TRUE(c.isOk());
    EXPECT_TRUE(c->report.has_footer && c->report.used_index);
    EXPECT_EQ(c->messages.size(), std::size_t(frames)) << "every chunk before the full disk";
    std::printf("full disk with %llu bytes free: %d frames, then closed with its index\n",
                static_cast<unsigned long long>(free_bytes), frames);
  }
  std::printf(
      "injected EIO/ENOSPC: %llu fault positions in a %llu-byte file, every one reported, "
      "%llu frames kept in all, 0 lost before the fault\n",
      static_cast<unsigned long long>(tried), static_cast<unsigned long long>(size),
      static_cast<unsigned long long>(frames_kept));
}

TEST(Mcap, AFailedFdatasyncIsReported) {
  test::TempDir dir;
  WriterOptions o;
  o.file_ops = std::make_shared<FaultyDisk>(FaultyDisk::Fault::kSyncFails, 0);
  auto w = Writer::create(dir.file("s.mcap"), o);
  ASSERT_TRUE(w.isOk());
  EXPECT_TRUE((*w)->sync().isOk());
  EXPECT_TRUE((*w)->sync().isOk());
  const Status s = (*w)->sync();
  ASSERT_FALSE(s.isOk());
  EXPECT_NE(s.message().find("fdatasync"), std::string::npos);
}

// The recorder over a disk that fails: `frames` small depth frames through a blocking queue.
// `after_submit(i, recorder)`, where given, runs after frame i is submitted.
RecorderStats recordThrough(const std::string& path, std::shared_ptr<FileOps> ops, int frames,
                            double segment_seconds = 0,
                            const std::function<void(int, DepthRecorder&)>& after_submit = {}) {
  RecorderOptions r;
  r.path = path;
  r.segment_seconds = segment_seconds;
  r.width = 32;
  r.height = 24;
  r.policy = QueuePolicy::kBlock;
  r.sync_every_frames = 5;
  r.file_ops = std::move(ops);
  auto recorder = DepthRecorder::start(r);
  EXPECT_TRUE(recorder.isOk()) << recorder.status().message();
  if (!recorder) return {};
  decode::DepthFramePool pool(4, [](std::size_t) { return decode::makeDepthFrame(32, 24); });
  std::mt19937 rng(7);
  for (int i = 0; i < frames; ++i) {
    auto handle = pool.acquire();
    while (!handle) handle = pool.acquire();
    decode::DepthFrame& f = **handle;
    for (std::size_t k = 0; k < f.depth.pixelCount(); ++k) {
      f.depth.data()[k] = 500.0f + float(rng() % 1000) * 0.1f;  // noisy: compresses little
      f.confidence.data()[k] = 0.5f;
      f.texture.data()[k] = uint8_t(rng());
    }
    f.sequence = uint64_t(i);
    f.captured = MonotonicTime(std::chrono::milliseconds(16 * (i + 1)));
    (*recorder)->submit(std::move(*handle).share());
    if (after_submit) after_submit(i, **recorder);
  }
  return (*recorder)->finish("test done", "{}");
}

uint64_t depthMessages(const Contents& c) {
  uint64_t n = 0;
  for (const Message& m : c.messages) n += topicOf(c, m.channel) == "/fringe/depth";
  return n;
}

TEST(Recorder, AnInjectedEioStopsTheRecordingAndEverythingBeforeItIsRecoverable) {
  test::TempDir dir;
  const std::string path = dir.file("eio.mcap");
  const RecorderStats whole = recordThrough(path, nullptr, 60);
  ASSERT_TRUE(whole.closed_cleanly);
  for (uint64_t at : {whole.bytes / 3, whole.bytes / 2, whole.bytes - 100}) {
    const RecorderStats s =
        recordThrough(path, std::make_shared<FaultyDisk>(FaultyDisk::Fault::kEioAtByte, at), 60);
    EXPECT_NE(s.error.find("Input/output error"), std::string::npos) << s.error;
    EXPECT_FALSE(s.closed_cleanly) << "a failing disk takes no summary";
    EXPECT_EQ(s.recorded + s.not_recorded_after_error, 60u) << "every frame accounted for";
    EXPECT_LE(s.durable, s.recorded);
    auto c = read(path, ReadMode::kLinear);
    ASSERT_TRUE(c.isOk());
    EXPECT_GE(depthMessages(*c), s.durable) << "every durable frame is in the file";
    EXPECT_GE(depthMessages(*c) + 1, s.recorded);
    std::printf(
        "injected EIO at byte %llu of %llu: %llu frames recorded, %llu durable, %llu in "
        "the file, %llu not recorded\n",
        static_cast<unsigned long long>(at), static_cast<unsigned long long>(whole.bytes),
        static_cast<unsigned long long>(s.recorded), static_cast<unsigned long long>(s.durable),
        static_cast<unsigned long long>(depthMessages(*c)),
        static_cast<unsigned long long>(s.not_recorded_after_error));
  }
}

TEST(Recorder, AFullDiskClosesTheRecordingWithTheReasonInside) {
  test::TempDir dir;
  const std::string path = dir.file("full.mcap");
  const RecorderStats whole = recordThrough(path, nullptr, 60);
  ASSERT_TRUE(whole.closed_cleanly);
  // The disk has room for about half the take plus the space kept to close the file.
  const uint64_t free_bytes = whole.bytes / 2 + 70000;
  const RecorderStats s = recordThrough(
      path, std::make_shared<FaultyDisk>(FaultyDisk::Fault::kEnospcAtByte, free_bytes), 60);
  EXPECT_NE(s.error.find("disk full"), std::string::npos) << s.error;
  EXPECT_TRUE(s.closed_cleanly) << "the space kept back took the summary";
  EXPECT_EQ(s.durable, s.recorded);
  EXPECT_EQ(s.recorded + s.not_recorded_after_error, 60u);
  auto c = read(path);
  ASSERT_TRUE(c.isOk());
  EXPECT_TRUE(c->report.has_footer && c->report.used_index);
  EXPECT_EQ(depthMessages(*c), s.recorded) << "nothing recorded was lost";
  bool write_error = false, stop = false;
  for (const Message& m : c->messages) {
    if (topicOf(*c, m.channel) != "/fringe/events") continue;
    const std::string e(m.data.begin(), m.data.end());
    write_error = write_error || e.find("\"write_error\"") != std::string::npos;
    stop = stop || e.find("\"stop\"") != std::string::npos;
  }
  EXPECT_TRUE(write_error && stop) << "the reason is in the file";
  std::printf(
      "full disk (%llu bytes free): %llu of 60 frames recorded, file closed with its "
      "index and the reason\n",
      static_cast<unsigned long long>(free_bytes), static_cast<unsigned long long>(s.recorded));
}

// A frame is two chunks (depth, then its texture): a disk that fills between them leaves the
// frame's depth in the file, and the frame counts as recorded, once.
TEST(Recorder, ADiskFullAtAnyPointOfAFrameCountsEveryFrameOnce) {
  test::TempDir dir;
  const std::string path = dir.file("full.mcap");
  const RecorderStats whole = recordThrough(path, nullptr, 60);
  ASSERT_TRUE(whole.closed_cleanly);
  const uint64_t frame_bytes = whole.bytes / 60;
  int between_chunks = 0;
  for (int k = 0; k < 24; ++k) {
    SCOPED_TRACE(k);
    const uint64_t free_bytes = whole.bytes / 2 + 70000 + uint64_t(k) * frame_bytes / 8;
    const RecorderStats s = recordThrough(
        path, std::make_shared<FaultyDisk>(FaultyDisk::Fault::kEnospcAtByte, free_bytes), 60);
    ASSERT_TRUE(s.closed_cleanly) << s.error;
    EXPECT_EQ(s.recorded + s.not_recorded_after_error, 60u) << "every frame accounted for once";
    auto c = read(path);
    ASSERT_TRUE(c.isOk());
    uint64_t textures = 0;
    for (const Message& m : c->messages) textures += topicOf(*c, m.channel) == "/fringe/texture";
    EXPECT_EQ(depthMessages(*c), s.recorded) << "recorded means its depth is in the file";
    between_chunks += textures < depthMessages(*c);
  }
  EXPECT_GT(between_chunks, 0) << "no fill point fell between a frame's depth and its texture";
}

// The sync thread: a disk that takes 150 ms per fdatasync (40 MB of clouds on an ordinary
// SSD) must not stall the writer, whose live queue holds 4 frames (67 ms at 60 fps).
TEST(Recorder, ASlowFdatasyncDoesNotStallTheWriter) {
  test::TempDir dir;
  const std::string path = dir.file("slow.mcap");
  auto disk = std::make_shared<FaultyDisk>(FaultyDisk::Fault::kSlowSync, 150);
  RecorderOptions r;
  r.path = path;
  r.width = 32;
  r.height = 24;
  r.policy = QueuePolicy::kDropOldest;
  r.queue_frames = 4;
  r.sync_every_frames = 5;
  r.file_ops = disk;
  auto recorder = DepthRecorder::start(r);
  ASSERT_TRUE(recorder.isOk()) << recorder.status().message();
  decode::DepthFramePool pool(8, [](std::size_t) { return decode::makeDepthFrame(32, 24); });
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 60; ++i) {
    std::this_thread::sleep_until(t0 + std::chrono::microseconds(16667 * i));
    auto handle = pool.acquire();
    while (!handle) handle = pool.acquire();
    decode::DepthFrame& f = **handle;
    for (std::size_t k = 0; k < f.depth.pixelCount(); ++k) f.depth.data()[k] = 600.0f + float(k % 7);
    f.sequence = uint64_t(i);
    f.captured = MonotonicTime(std::chrono::milliseconds(16 * (i + 1)));
    (*recorder)->submit(std::move(*handle).share());
  }
  const RecorderStats s = (*recorder)->finish("test done", "{}");
  EXPECT_TRUE(s.closed_cleanly) << s.error;
  EXPECT_EQ(s.dropped_queue_full, 0u) << "the writer waited for the disk";
  EXPECT_EQ(s.recorded, 60u);
  EXPECT_EQ(s.durable, 60u) << "close() syncs the rest";
  EXPECT_GE(disk->syncs.load(), 3) << "syncs ran while the frames were written";
  auto c = read(path);
  ASSERT_TRUE(c.isOk());
  EXPECT_EQ(depthMessages(*c), 60u);
}

// A sync that fails in the background stops the recorder as a failed write does: the error
// says so, every frame is counted once, and what was synced is in the file.
TEST(Recorder, AFailedBackgroundSyncStopsTheRecordingWithItsReason) {
  test::TempDir dir;
  const std::string path = dir.file("sync.mcap");
  // The third sync fails. Until it has, each frame is written before the next goes in (the
  // writer asks for a sync every 5); then, the failure given a moment to land, the rest go in at
  // once: the recorder must stop on it rather than record them.
  auto disk = std::make_shared<FaultyDisk>(FaultyDisk::Fault::kSyncFails, 0);
  bool failure_landed = false;
  const RecorderStats s = recordThrough(path, disk, 60, 0, [&](int i, DepthRecorder& recorder) {
    if (failure_landed) return;
    if (disk->syncs.load() > 2) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      failure_landed = true;
      return;
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (recorder.recorded() < uint64_t(i) + 1 && disk->syncs.load() <= 2 &&
           std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
  });
  EXPECT_TRUE(failure_landed) << "the third sync never ran";
  EXPECT_NE(s.error.find("fdatasync"), std::string::npos) << s.error;
  EXPECT_EQ(s.recorded + s.not_recorded_after_error, 60u) << "every frame accounted for";
  EXPECT_LT(s.recorded, 60u) << "the recorder stopped on the failed sync";
  EXPECT_LE(s.durable, s.recorded);
  auto c = read(path, ReadMode::kLinear);
  ASSERT_TRUE(c.isOk());
  EXPECT_GE(depthMessages(*c), s.durable);
}

TEST(Recorder, SegmentsRollOverByDurationAndEachOpensOnItsOwn) {
  test::TempDir dir;
  // 60 frames 16 ms apart (0.96 s) in 0.25 s segments.
  const RecorderStats s = recordThrough(dir.file("take.mcap"), nullptr, 60, 0.25);
  ASSERT_TRUE(s.closed_cleanly) << s.error;
  ASSERT_EQ(s.files.size(), 4u);
  uint64_t depth = 0, previous_last = 0;
  for (std::size_t k = 0; k < s.files.size(); ++k) {
    EXPECT_EQ(s.files[k], dir.file("take_" + std::to_string(k) + ".mcap"));
    auto c = read(s.files[k]);
    ASSERT_TRUE(c.isOk()) << s.files[k];
    EXPECT_TRUE(c->report.has_footer) << "every segment is a closed file";
    ASSERT_EQ(c->metadata.size(), 1u);
    EXPECT_EQ(c->metadata[0].second.at("segment"), std::to_string(k));
    uint64_t first = UINT64_MAX, last = 0;
    for (const Message& m : c->messages) {
      if (topicOf(*c, m.channel) != "/fringe/depth") continue;
      first = std::min<uint64_t>(first, m.sequence);
      last = std::max<uint64_t>(last, m.sequence);
      ++depth;
    }
    if (k > 0) {
      EXPECT_EQ(first, previous_last + 1) << "segments continue without a gap";
    }
    previous_last = last;
  }
  EXPECT_EQ(depth, 60u);
}

TEST(Recorder, TheMemoryCapBoundsTheQueue) {
  test::TempDir dir;
  RecorderOptions r;
  r.path = dir.file("cap.mcap");
  r.width = 1920;
  r.height = 1080;
  r.queue_frames = 16;
  r.memory_cap_bytes = 160u << 20;  // a 1080p depth frame holds ~52 MB with its cloud
  auto recorder = DepthRecorder::start(r);
  ASSERT_TRUE(recorder.isOk());
  EXPECT_EQ((*recorder)->capacity(), 3u);
  r.memory_cap_bytes = 1;
  r.path = dir.file("cap2.mcap");
  auto tiny = DepthRecorder::start(r);
  ASSERT_TRUE(tiny.isOk());
  EXPECT_EQ((*tiny)->capacity(), 2u) << "never fewer than 2";
  r.width = 0;
  EXPECT_FALSE(DepthRecorder::start(r).isOk()) << "the options are checked";
}

TEST(Mcap, RefusesWhatIsNotMcap) {
  test::TempDir dir;
  std::ofstream(dir.file("x.mcap")) << "not a recording";
  auto c = read(dir.file("x.mcap"));
  ASSERT_FALSE(c.isOk());
  EXPECT_NE(c.status().message().find("not an MCAP file"), std::string::npos);
  EXPECT_FALSE(read(dir.file("missing.mcap")).isOk());
}

}  // namespace
}  // namespace fringe::io::mcap
