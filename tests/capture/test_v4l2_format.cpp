// The V4L2 source's device-free parts: every format's buffer written into a pool frame (row
// pitch padding, Y10/Y12 shifted to MSB-aligned words, the luma of packed and planar YUV, MJPEG
// decoded), short and corrupt buffers rejected, fourcc names, and the option checks. The
// driver-facing parts run against the kernel's own drivers in the VM suite (tests/vm/).
#include <gtest/gtest.h>
#include <linux/videodev2.h>

#include <array>
#include <opencv2/imgcodecs.hpp>
#include <utility>
#include <vector>

#include "fringe/capture/v4l2_camera.h"

namespace fringe::capture {
namespace {

constexpr int kW = 6, kH = 4, kPad = 10;  // row pitch padded past the pixels

uint8_t lumaAt(int x, int y) {
  return uint8_t(17 * x + 41 * y + 3);
}

TEST(V4l2Format, GreyAndPlanarYuvCopyTheLumaRows) {
  for (const uint32_t fourcc : {V4L2_PIX_FMT_GREY, V4L2_PIX_FMT_NV12, V4L2_PIX_FMT_NV21,
                                V4L2_PIX_FMT_YUV420, V4L2_PIX_FMT_YVU420}) {
    const int pitch = kW + kPad;
    std::vector<uint8_t> buffer(std::size_t(pitch) * kH * 2, 0xEE);  // chroma after the luma
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) buffer[std::size_t(y * pitch + x)] = lumaAt(x, y);
    Frame frame = makeFrame(kW, kH, 8);
    ASSERT_TRUE(
        convertV4l2Buffer(fourcc, buffer.data(), buffer.size(), kW, kH, pitch, frame).isOk())
        << fourccText(fourcc);
    EXPECT_EQ(frame.info.bit_depth, 8);
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x)
        EXPECT_EQ(frame.pixels8.at(x, y), lumaAt(x, y)) << fourccText(fourcc);
  }
}

TEST(V4l2Format, PackedYuvKeepsTheLumaBytes) {
  for (const uint32_t fourcc : {V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_UYVY}) {
    const int pitch = 2 * kW + kPad;
    std::vector<uint8_t> buffer(std::size_t(pitch) * kH, 0x80);
    const int offset = fourcc == V4L2_PIX_FMT_YUYV ? 0 : 1;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) buffer[std::size_t(y * pitch + 2 * x + offset)] = lumaAt(x, y);
    Frame frame = makeFrame(kW, kH, 8);
    ASSERT_TRUE(
        convertV4l2Buffer(fourcc, buffer.data(), buffer.size(), kW, kH, pitch, frame).isOk());
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x)
        EXPECT_EQ(frame.pixels8.at(x, y), lumaAt(x, y)) << fourccText(fourcc);
  }
}

TEST(V4l2Format, RgbBecomesBt601Luma) {
  const int pitch = 3 * kW + kPad;
  std::vector<uint8_t> rgb(std::size_t(pitch) * kH, 0), bgr(std::size_t(pitch) * kH, 0);
  auto colour = [](int x, int y) {
    return std::array<int, 3>{(x * 40) % 256, (y * 60 + 10) % 256, (x * y * 13 + 7) % 256};
  };
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      for (int c = 0; c < 3; ++c) {
        rgb[std::size_t(y * pitch + 3 * x + c)] = uint8_t(colour(x, y)[std::size_t(c)]);
        bgr[std::size_t(y * pitch + 3 * x + c)] = uint8_t(colour(x, y)[std::size_t(2 - c)]);
      }
  for (const auto& [fourcc, data] :
       {std::pair{V4L2_PIX_FMT_RGB24, &rgb}, std::pair{V4L2_PIX_FMT_BGR24, &bgr}}) {
    Frame frame = makeFrame(kW, kH, 8);
    ASSERT_TRUE(convertV4l2Buffer(fourcc, data->data(), data->size(), kW, kH, pitch, frame).isOk());
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        const auto c = colour(x, y);
        const double luma = 0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2];
        EXPECT_NEAR(frame.pixels8.at(x, y), luma, 1.0) << fourccText(fourcc);
      }
  }
}

TEST(V4l2Format, DeepMonoBecomesMsbAlignedWords) {
  const struct {
    uint32_t fourcc;
    int depth;
  } formats[] = {{V4L2_PIX_FMT_Y10, 10}, {V4L2_PIX_FMT_Y12, 12}, {V4L2_PIX_FMT_Y16, 16}};
  for (const auto& f : formats) {
    const int pitch = 2 * kW + kPad;
    std::vector<uint8_t> buffer(std::size_t(pitch) * kH, 0);
    auto value = [&](int x, int y) { return uint16_t((x * 977 + y * 131 + 5) % (1 << f.depth)); };
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        buffer[std::size_t(y * pitch + 2 * x)] = uint8_t(value(x, y) & 0xff);
        buffer[std::size_t(y * pitch + 2 * x + 1)] = uint8_t(value(x, y) >> 8);
      }
    Frame frame = makeFrame(kW, kH, f.depth);
    ASSERT_TRUE(
        convertV4l2Buffer(f.fourcc, buffer.data(), buffer.size(), kW, kH, pitch, frame).isOk());
    EXPECT_EQ(frame.info.bit_depth, f.depth);
    EXPECT_EQ(v4l2BitDepth(f.fourcc), f.depth);
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x)
        EXPECT_EQ(frame.pixels16.at(x, y), uint16_t(value(x, y) << (16 - f.depth))) << f.depth;
  }
}

TEST(V4l2Format, MjpegIsDecodedToGrey) {
  cv::Mat grey(kH * 4, kW * 4, CV_8UC1);
  for (int y = 0; y < grey.rows; ++y)
    for (int x = 0; x < grey.cols; ++x)
      grey.at<uint8_t>(y, x) = uint8_t(x < grey.cols / 2 ? 40 : 210);
  std::vector<uint8_t> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", grey, jpeg, {cv::IMWRITE_JPEG_QUALITY, 95}));
  Frame frame = makeFrame(grey.cols, grey.rows, 8);
  ASSERT_TRUE(convertV4l2Buffer(V4L2_PIX_FMT_MJPEG, jpeg.data(), jpeg.size(), grey.cols, grey.rows,
                                0, frame)
                  .isOk());
  EXPECT_NEAR(frame.pixels8.at(1, 1), 40, 3);
  EXPECT_NEAR(frame.pixels8.at(grey.cols - 2, 1), 210, 3);
  // A truncated JPEG, garbage, and a JPEG of another size are errors, not crashes.
  Status s = convertV4l2Buffer(V4L2_PIX_FMT_MJPEG, jpeg.data(), 20, grey.cols, grey.rows, 0, frame);
  EXPECT_FALSE(s.isOk());
  std::vector<uint8_t> junk(500, 0x5a);
  s = convertV4l2Buffer(V4L2_PIX_FMT_MJPEG, junk.data(), junk.size(), grey.cols, grey.rows, 0,
                        frame);
  EXPECT_NE(s.message().find("not a decodable JPEG"), std::string::npos) << s.message();
  Frame other = makeFrame(8, 8, 8);
  s = convertV4l2Buffer(V4L2_PIX_FMT_MJPEG, jpeg.data(), jpeg.size(), 8, 8, 0, other);
  EXPECT_NE(s.message().find("not the 8x8 negotiated"), std::string::npos) << s.message();
}

TEST(V4l2Format, ShortBuffersAndPitchesAreRejected) {
  std::vector<uint8_t> buffer(std::size_t(kW) * kH - 1);
  Frame frame = makeFrame(kW, kH, 8);
  Status s = convertV4l2Buffer(V4L2_PIX_FMT_GREY, buffer.data(), buffer.size(), kW, kH, kW, frame);
  EXPECT_NE(s.message().find("needs 24"), std::string::npos) << s.message();
  s = convertV4l2Buffer(V4L2_PIX_FMT_YUYV, buffer.data(), buffer.size(), kW, kH, kW, frame);
  EXPECT_NE(s.message().find("row pitch 6 is shorter"), std::string::npos) << s.message();
  // The last row needs only its pixels, not a whole pitch.
  std::vector<uint8_t> exact(std::size_t(kW + kPad) * (kH - 1) + kW);
  EXPECT_TRUE(
      convertV4l2Buffer(V4L2_PIX_FMT_GREY, exact.data(), exact.size(), kW, kH, kW + kPad, frame)
          .isOk());
}

TEST(V4l2Format, FourccNamesAndOptionChecks) {
  EXPECT_EQ(fourccText(V4L2_PIX_FMT_GREY), "GREY");
  EXPECT_EQ(fourccText(V4L2_PIX_FMT_Y16), "Y16");
  EXPECT_EQ(fourccFromText("y16"), V4L2_PIX_FMT_Y16);
  EXPECT_EQ(fourccFromText("MJPEG"), V4L2_PIX_FMT_MJPEG);
  EXPECT_EQ(fourccFromText("RGB3"), V4L2_PIX_FMT_RGB24);
  EXPECT_EQ(fourccFromText("BA81"), 0u) << "Bayer is not read";
  V4l2Options o;
  EXPECT_TRUE(o.check().empty());
  o.format = "BA81";
  o.width = 640;
  o.buffers = 1;
  const auto problems = o.check();
  ASSERT_EQ(problems.size(), 3u);
  EXPECT_NE(problems[0].find("WxH"), std::string::npos);
  EXPECT_NE(problems[1].find("2 to 32 driver buffers"), std::string::npos);
  EXPECT_NE(problems[2].find("unknown camera format 'BA81'"), std::string::npos);
  // open() reports all three in one line, not the first alone.
  auto cam = V4l2Camera::open(o);
  ASSERT_FALSE(cam);
  const std::string message = cam.status().message();
  EXPECT_EQ(message, problems[0] + "; " + problems[1] + "; " + problems[2]);
  EXPECT_EQ(message.find('\n'), std::string::npos);
}

TEST(V4l2Camera, BadDevicePathsAreOneLineErrors) {
  V4l2Options o;
  o.device = "/dev/fringe-no-such-camera";
  auto cam = V4l2Camera::open(o);
  ASSERT_FALSE(cam);
  EXPECT_EQ(cam.status().code(), ErrorCode::kNotFound);
  EXPECT_NE(cam.status().message().find("no such camera device"), std::string::npos);
  o.device = "/dev/null";
  cam = V4l2Camera::open(o);
  ASSERT_FALSE(cam);
  EXPECT_NE(cam.status().message().find("is not a V4L2 device"), std::string::npos);
  o.device = "/etc/hostname";
  cam = V4l2Camera::open(o);
  ASSERT_FALSE(cam);
  EXPECT_NE(cam.status().message().find("not a device node"), std::string::npos);
}

}  // namespace
}  // namespace fringe::capture
