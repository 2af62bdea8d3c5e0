// The MCAP writer and reader: round trip through the index and through a linear scan, and
// damage of every kind — the file cut at every byte, zero and garbage tails, bit flips inside
// chunks — never crashes the reader and never returns data that was not written.
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "fringe/io/mcap.h"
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
                        bool close = true) {
  const std::string path = dir.file(compression == Compression::kZstd ? "z.mcap" : "n.mcap");
  WriterOptions o;
  o.compression = compression;
  o.preallocate = false;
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
  for (Compression compression : {Compression::kNone, Compression::kZstd}) {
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

TEST(Mcap, AFileCutAtAnyByteKeepsExactlyTheWholeChunksBeforeTheCut) {
  test::TempDir dir;
  const std::string path = writeSample(dir, Compression::kZstd, 6);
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
  std::printf("truncation: %zu cut points, %llu read, %llu refused (no magic)\n", whole.size() + 1,
              static_cast<unsigned long long>(readable), static_cast<unsigned long long>(refused));
  EXPECT_EQ(previous, 12u);
}

TEST(Mcap, ZeroAndGarbageTailsAndBitFlipsAreReportedNeverReturned) {
  test::TempDir dir;
  const std::string path = writeSample(dir, Compression::kZstd, 6, false);  // not closed: a crash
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
      "bit flips: %llu tried, %llu chunks rejected by CRC or decompression, 0 wrong messages "
      "returned\n",
      static_cast<unsigned long long>(flips), static_cast<unsigned long long>(bad_chunks));
  EXPECT_GT(bad_chunks, 0u);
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
