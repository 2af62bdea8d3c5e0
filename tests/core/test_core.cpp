// core: Image reuse, views, Result/Status, exit codes, logging configuration.
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <vector>

#include "fringe/core/image.h"
#include "fringe/core/log.h"
#include "fringe/core/result.h"

namespace fringe {
namespace {

TEST(Image, ResetReusesTheAllocationWhenLargeEnough) {
  Image<float> image(64, 32);
  const float* first = image.data();
  image.reset(32, 32);
  EXPECT_EQ(image.data(), first);
  EXPECT_EQ(image.width(), 32);
  image.reset(64, 32);
  EXPECT_EQ(image.data(), first);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(first) % 64, 0u);
}

// A new allocation is faulted in by reset() (every page resident, zeros), so a pool or
// decoder set up before the camera starts does not make its first frames late.
TEST(Image, ANewAllocationIsResidentAndZeroed) {
  Image<float> img;
  img.reset(1024, 1024);  // 4 MB: its own mapping, untouched pages would not be resident
  const long page = sysconf(_SC_PAGESIZE);
  const auto begin = reinterpret_cast<uintptr_t>(img.data());
  const uintptr_t first = (begin + uintptr_t(page) - 1) / uintptr_t(page) * uintptr_t(page);
  const uintptr_t end = (begin + img.pixelCount() * sizeof(float)) / uintptr_t(page) * uintptr_t(page);
  ASSERT_GT(end, first);
  std::vector<unsigned char> resident((end - first) / uintptr_t(page));
  ASSERT_EQ(mincore(reinterpret_cast<void*>(first), end - first, resident.data()), 0);
  std::size_t missing = 0;
  for (unsigned char r : resident) missing += (r & 1) == 0;
  EXPECT_EQ(missing, 0u) << "of " << resident.size() << " pages";
  for (std::size_t i = 0; i < img.pixelCount(); i += 4099) EXPECT_EQ(img.data()[i], 0.0f);
}

TEST(Image, ViewsAddressRowsByStride) {
  Image<uint8_t> image(4, 3);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 4; ++x) image.at(x, y) = uint8_t(y * 10 + x);
  ImageView<const uint8_t> view = image.cview();
  EXPECT_EQ(view.at(3, 2), 23);
  ImageView<const uint8_t> sub(image.data() + 1, 2, 3, 4);  // columns 1..2
  EXPECT_EQ(sub.at(1, 1), 12);
  EXPECT_FALSE(sub.contiguous());
}

TEST(Image, MoveLeavesTheSourceEmpty) {
  Image<int> a(5, 5);
  Image<int> b = std::move(a);
  EXPECT_EQ(b.width(), 5);
  EXPECT_TRUE(a.empty());  // NOLINT(bugprone-use-after-move): checking the moved-from state
}

TEST(Result, CarriesValueOrStatus) {
  Result<int> ok = 7;
  ASSERT_TRUE(ok);
  EXPECT_EQ(*ok, 7);
  Result<int> bad = badInput("broken");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.status().code(), ErrorCode::kBadInput);
  EXPECT_EQ(bad.status().withContext("reading a.png").message(), "reading a.png: broken");
}

TEST(Result, EveryProblemGoesIntoOneLine) {
  EXPECT_EQ(joinProblems({}), "");
  EXPECT_EQ(joinProblems({"the ring needs 2 frames"}), "the ring needs 2 frames");
  EXPECT_EQ(joinProblems({"a", "", "b", "c"}), "a; b; c");
}

TEST(Result, ExitCodesSeparateBadInputFromRuntimeFailures) {
  EXPECT_EQ(exitCodeFor(ErrorCode::kInvalidArgument), 2);
  EXPECT_EQ(exitCodeFor(ErrorCode::kBadInput), 2);
  EXPECT_EQ(exitCodeFor(ErrorCode::kNotFound), 2);
  EXPECT_EQ(exitCodeFor(ErrorCode::kIo), 1);
  EXPECT_EQ(exitCodeFor(ErrorCode::kOk), 0);
}

TEST(Log, ConfiguresPerCategoryAndRejectsGarbage) {
  ASSERT_TRUE(configureLogging("decode=debug,io=error"));
  EXPECT_TRUE(logEnabled(LogCategory::kDecode, LogLevel::kDebug));
  EXPECT_FALSE(logEnabled(LogCategory::kIo, LogLevel::kWarn));
  EXPECT_FALSE(configureLogging("decode=loud"));
  EXPECT_FALSE(configureLogging("nosuch=debug"));
  EXPECT_TRUE(logEnabled(LogCategory::kDecode, LogLevel::kDebug));  // unchanged by a bad spec
  ASSERT_TRUE(configureLogging("warn"));
  EXPECT_FALSE(logEnabled(LogCategory::kDecode, LogLevel::kInfo));
}

}  // namespace
}  // namespace fringe
