// The calibration workflow against rendered sessions: the virtual rig renders a printed board
// (footprint-integrated, so its corners sit at sub-pixel positions) at random poses in front of
// a camera and projector of known calibration, the real detectors and fits run on the images,
// and what they recover must match the truth. Bounds are stated per test; they are a few times
// the spread seen over seeds, well above the rendering noise (read noise 1 grey level, 0.6 px
// optical blur), so a regression in detection or fitting shows.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "calibration_fixtures.h"
#include "fringe/decode/calibration.h"
#include "fringe/io/calibration_file.h"
#include "fringe/io/writers.h"
#include "fringe/calibrate/plane_check.h"
#include "fringe/calibrate/session.h"
#include "test_support.h"
#include "fringe/calibrate/virtual_session.h"

namespace fringe::calibrate {
namespace {

using namespace fixtures;  // NOLINT(google-build-using-namespace): the shared set-up

constexpr double kPi = 3.14159265358979323846;

TEST(CalibrationDiagnostics, TooFewViewsAreRefusedWithTheReason) {
  test::TempDir dir;
  ASSERT_TRUE(renderVirtualSession(cameraOnly(1), dir.path()).isOk());
  auto images = loadBoardImages(dir.path());
  ASSERT_TRUE(images.isOk());
  auto fit = calibrateCamera(standardOptions().board, *images, CalibrationOptions{});
  ASSERT_FALSE(fit.isOk());
  EXPECT_EQ(fit.status().code(), ErrorCode::kBadInput);
  EXPECT_NE(fit.status().message().find("1 view with the board found"), std::string::npos)
      << fit.status().message();
  EXPECT_NE(fit.status().message().find("at least 3"), std::string::npos);
}

TEST(CalibrationDiagnostics, PureTranslationsAreRefused) {
  test::TempDir dir;
  auto o = cameraOnly(6);
  o.parallel_views = true;
  ASSERT_TRUE(renderVirtualSession(o, dir.path()).isOk());
  auto images = loadBoardImages(dir.path());
  ASSERT_TRUE(images.isOk());
  auto fit = calibrateCamera(o.board, *images, CalibrationOptions{});
  ASSERT_FALSE(fit.isOk());
  EXPECT_NE(fit.status().message().find("pure translation"), std::string::npos)
      << fit.status().message();
  EXPECT_NE(fit.status().message().find("tilt it"), std::string::npos);
}

TEST(CalibrationDiagnostics, FewViewsTurnedAboutOneAxisAreWarnedAbout) {
  test::TempDir dir;
  auto o = cameraOnly(6);
  o.one_axis = true;
  ASSERT_TRUE(renderVirtualSession(o, dir.path()).isOk());
  auto images = loadBoardImages(dir.path());
  ASSERT_TRUE(images.isOk());
  auto fit = calibrateCamera(o.board, *images, CalibrationOptions{});
  ASSERT_TRUE(fit.isOk()) << fit.status().message();
  for (const auto& w : fit->warnings) std::printf("warning: %s\n", w.c_str());
  EXPECT_TRUE(anyContains(fit->warnings, "turned about one axis only"));
  EXPECT_TRUE(anyContains(fit->warnings, "only 6 views"));
}

TEST(CalibrationDiagnostics, MissingBlurredAndDuplicateViewsAreLeftOutAndNamed) {
  test::TempDir dir;
  ASSERT_TRUE(renderVirtualSession(cameraOnly(5), dir.path()).isOk());
  auto images = loadBoardImages(dir.path());
  ASSERT_TRUE(images.isOk());
  // A duplicate (the board not moved), an empty frame, a blurred one.
  NamedImage duplicate{"again",
                       Image<uint8_t>((*images)[0].pixels.width(), (*images)[0].pixels.height())};
  std::copy((*images)[0].pixels.data(),
            (*images)[0].pixels.data() + (*images)[0].pixels.pixelCount(), duplicate.pixels.data());
  NamedImage empty{"empty", Image<uint8_t>(duplicate.pixels.width(), duplicate.pixels.height())};
  empty.pixels.fill(40);
  auto blurred_options = cameraOnly(1);
  blurred_options.photometric.camera_blur_pixels = 3.5;
  blurred_options.seed = 99;
  ASSERT_TRUE(renderVirtualSession(blurred_options, dir.file("blurred")).isOk());
  auto blurred = loadGrey8(dir.file("blurred/view-01/board.png"));
  ASSERT_TRUE(blurred.isOk());
  images->push_back(std::move(duplicate));
  images->push_back(std::move(empty));
  images->push_back({"blurred", std::move(blurred.value())});
  auto fit = calibrateCamera(standardOptions().board, *images, CalibrationOptions{});
  ASSERT_TRUE(fit.isOk()) << fit.status().message();
  std::map<std::string, std::string> notes;
  for (const auto& v : fit->views) {
    std::printf("%s: %s%s\n", v.name.c_str(), v.camera ? "used" : "left out: ", v.note.c_str());
    notes[v.name] = v.camera ? "" : v.note;
  }
  EXPECT_NE(notes["again"].find("a duplicate of view-01"), std::string::npos);
  EXPECT_NE(notes["empty"].find("no 8x6-corner checkerboard found"), std::string::npos);
  EXPECT_NE(notes["blurred"].find("blurred"), std::string::npos);
  EXPECT_EQ(fit->camera.views.size(), 5u);
}

TEST(CalibrationBoards, CharucoBoardsCalibrateTheCamera) {
  test::TempDir dir;
  auto o = cameraOnly(14);
  o.board = *parseBoardSpec("charuco:8x6:30:22:5x5_100");
  o.max_tilt_degrees = 35;
  ASSERT_TRUE(renderVirtualSession(o, dir.path()).isOk());
  auto images = loadBoardImages(dir.path());
  ASSERT_TRUE(images.isOk());
  auto fit = calibrateCamera(o.board, *images, CalibrationOptions{});
  ASSERT_TRUE(fit.isOk()) << fit.status().message();
  for (const auto& v : fit->views)
    if (!v.camera) std::printf("%s left out: %s\n", v.name.c_str(), v.note.c_str());
  std::printf("charuco: %zu views used, %.3f px rms\n", fit->camera.views.size(),
              fit->camera.rms_px);
  expectLensNear("charuco camera", fit->rig.camera, o.truth.camera, 0.003, 4.0, 0.01, 0.05);
  EXPECT_LT(fit->camera.rms_px, 0.15);
}

TEST(CalibrationBoards, SpecsParseAndBadOnesSayWhy) {
  auto checker = parseBoardSpec("checker:9x7:25:blank=200");
  ASSERT_TRUE(checker.isOk());
  EXPECT_EQ(checker->cornerCount(), 48);
  EXPECT_EQ(checker->toString(), "checker:9x7:25:blank=200");
  EXPECT_FLOAT_EQ(checker->corners()[9].x, 50.0f);  // corner (1, 1)
  EXPECT_FLOAT_EQ(checker->corners()[9].y, 50.0f);
  auto charuco = parseBoardSpec("charuco:10x7:20:15");
  ASSERT_TRUE(charuco.isOk());
  EXPECT_EQ(charuco->dictionary, "5x5_100");
  for (const auto& [text, why] : std::vector<std::pair<std::string, std::string>>{
           {"checker:8x8:25", "different square counts"},
           {"checker:9x7", "expected checker:CxR"},
           {"charuco:10x7:20:25", "smaller than the square"},
           {"charuco:10x7:20:15:7x7_9", "unknown ArUco dictionary"},
           {"charuco:30x30:20:15:4x4_50", "more markers than"},
           {"square:9x7:25", "expected checker:CxR"},
           {"checker:9x7:-3", "square size"}}) {
    auto parsed = parseBoardSpec(text);
    ASSERT_FALSE(parsed.isOk()) << text;
    EXPECT_NE(parsed.status().message().find(why), std::string::npos)
        << text << ": " << parsed.status().message();
  }
  auto sheet = drawSheet(*checker, 0.5, 10.0);
  ASSERT_TRUE(sheet.isOk());
  EXPECT_EQ(sheet->pixels.width(), (225 + 200 + 20) * 2);
  EXPECT_EQ(sheet->pixels.height(), (175 + 20) * 2);
  EXPECT_EQ(sheet->pixels.at(20 + 5, 20 + 5), 0);       // the first square is black
  EXPECT_EQ(sheet->pixels.at(20 + 55, 20 + 5), 255);    // the second white
  EXPECT_FALSE(drawSheet(*checker, 0.3, 10.0).isOk());  // 25 mm is not whole 0.3 mm pixels
}

TEST(CalibrationSessions, SessionFilesRoundTripAndBadOnesSayWhy) {
  test::TempDir dir;
  SessionSpec spec;
  spec.board = *parseBoardSpec("charuco:10x7:20:15:4x4_100:blank=120");
  spec.projector_width = 1920;
  spec.projector_height = 1080;
  spec.period = 24;
  spec.checker.square_px = 50;
  spec.views = {{"view-01", {100, 200}}, {"view-02", {300, 50}}};
  ASSERT_TRUE(writeSessionSpec(dir.path(), spec).isOk());
  auto read = readSessionSpec(dir.path());
  ASSERT_TRUE(read.isOk()) << read.status().message();
  EXPECT_EQ(read->board.toString(), spec.board.toString());
  EXPECT_EQ(read->projector_width, 1920);
  EXPECT_EQ(read->period, 24);
  EXPECT_EQ(read->checker.square_px, 50);
  ASSERT_EQ(read->views.size(), 2u);
  EXPECT_EQ(read->views[1].checker_origin, cv::Point2i(300, 50));
  for (
      const auto& [text, why] : std::vector<std::pair<std::string, std::string>>{
          {"{", "session.json"},
          {R"({"format":"something"})", "not a Fringe calibration session"},
          {R"({"format":"fringe-calibration-session","version":2})", "version 2"},
          {R"({"format":"fringe-calibration-session","version":1,"board":"checker:9x7:25","projector":[1024,768],
               "period":16,"checker":{"squares":[8,6],"square_px":40},"views":[{"name":"../x"}]})",
           "not a plain folder name"}}) {
    std::ofstream(dir.file("session.json")) << text;
    auto bad = readSessionSpec(dir.path());
    ASSERT_FALSE(bad.isOk()) << text;
    EXPECT_NE(bad.status().message().find(why), std::string::npos) << bad.status().message();
  }
  auto missing = readSessionSpec(dir.file("nowhere"));
  ASSERT_FALSE(missing.isOk());
  EXPECT_EQ(missing.status().code(), ErrorCode::kNotFound);
}

}  // namespace
}  // namespace fringe::calibrate
