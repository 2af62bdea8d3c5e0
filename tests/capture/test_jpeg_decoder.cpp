// The MJPEG cameras' background decoder: frames come back decoded one call later, in order,
// with their own info; a JPEG that does not decode, or decodes to another size, is an error for
// that frame alone; the decoder keeps going and shuts down with a decode in flight.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "jpeg_decoder.h"

namespace fringe::capture::internal {
namespace {

std::vector<uint8_t> jpegOf(int width, int height, uint8_t grey) {
  const cv::Mat picture(height, width, CV_8UC1, cv::Scalar(grey));
  std::vector<uint8_t> out;
  EXPECT_TRUE(cv::imencode(".jpg", picture, out, {cv::IMWRITE_JPEG_QUALITY, 95}));
  return out;
}

FrameInfo infoFor(uint64_t sequence) {
  FrameInfo info;
  info.sequence = sequence;
  info.pattern_index = int(sequence % 3);
  return info;
}

TEST(BackgroundJpegDecoder, ReturnsEachFrameDecodedOneCallLaterInOrder) {
  BackgroundJpegDecoder decoder(64, 48, 1 << 16);
  Frame out = makeFrame(64, 48, 8);
  for (uint64_t k = 0; k < 8; ++k) {
    const auto jpeg = jpegOf(64, 48, uint8_t(20 + 25 * k));
    auto got = decoder.exchange(jpeg.data(), jpeg.size(), infoFor(k), out);
    ASSERT_TRUE(got) << got.status().message();
    if (k == 0) {
      EXPECT_FALSE(*got) << "nothing before the first frame";
      continue;
    }
    ASSERT_TRUE(*got);
    EXPECT_EQ(out.info.sequence, k - 1);
    EXPECT_EQ(out.info.pattern_index, int((k - 1) % 3));
    EXPECT_EQ(out.info.bit_depth, 8);
    EXPECT_NEAR(out.pixels8.at(10, 10), double(20 + 25 * (k - 1)), 2) << k;
    EXPECT_NEAR(out.pixels8.at(63, 47), double(20 + 25 * (k - 1)), 2) << k;
  }
  EXPECT_GE(decoder.decoded(), 7u);
}

TEST(BackgroundJpegDecoder, ABadFrameIsAnErrorForThatFrameAlone) {
  BackgroundJpegDecoder decoder(64, 48, 1 << 16);
  Frame out = makeFrame(64, 48, 8);
  const auto good = jpegOf(64, 48, 100), wrong_size = jpegOf(32, 32, 100);
  const std::vector<uint8_t> junk(300, 0x5a);
  ASSERT_TRUE(decoder.exchange(good.data(), good.size(), infoFor(0), out));
  ASSERT_TRUE(decoder.exchange(junk.data(), junk.size(), infoFor(1), out));  // returns frame 0
  auto bad = decoder.exchange(good.data(), good.size(), infoFor(2), out);    // frame 1: junk
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.status().message().find("not a decodable JPEG"), std::string::npos);
  ASSERT_TRUE(decoder.exchange(wrong_size.data(), wrong_size.size(), infoFor(3), out));  // frame 2
  EXPECT_EQ(out.info.sequence, 2u);
  auto sized = decoder.exchange(good.data(), good.size(), infoFor(4), out);  // frame 3: 32x32
  ASSERT_FALSE(sized);
  EXPECT_NE(sized.status().message().find("32x32, not the 64x48 negotiated"), std::string::npos)
      << sized.status().message();
  auto next = decoder.exchange(good.data(), good.size(), infoFor(5), out);
  ASSERT_TRUE(next);
  EXPECT_EQ(out.info.sequence, 4u) << "back to normal";
  std::vector<uint8_t> huge((1 << 16) + 1, 0);
  auto too_big = decoder.exchange(huge.data(), huge.size(), infoFor(6), out);
  ASSERT_FALSE(too_big);
  EXPECT_NE(too_big.status().message().find("larger than its buffer"), std::string::npos);
}

TEST(BackgroundJpegDecoder, ShutsDownWithADecodeInFlight) {
  for (int i = 0; i < 20; ++i) {
    BackgroundJpegDecoder decoder(640, 480, 1 << 20);
    Frame out = makeFrame(640, 480, 8);
    const auto jpeg = jpegOf(640, 480, 77);
    ASSERT_TRUE(decoder.exchange(jpeg.data(), jpeg.size(), infoFor(0), out));
  }  // the destructor joins the decoder thread, decoding or not
}

}  // namespace
}  // namespace fringe::capture::internal
