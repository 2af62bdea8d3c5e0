// The live preview rendered for real (GLFW + OpenGL 3.3 core on Mesa's llvmpipe, under Xvfb
// when there is no display) and read back from the framebuffer: points land on the pixels the
// camera saw them at, colours are the texture or the documented colour map, the background is
// untouched elsewhere; the preview keeps up with a 60 fps producer by skipping frames, never
// holding the producer up. Screenshots go to build/test-artifacts/.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "fringe/io/image_io.h"
#include "fringe/io/model_file.h"
#include "fringe/io/writers.h"
#include "fringe/render/preview_window.h"
#include "fringe/render/projector_window.h"
#include "fringe/render/view_math.h"
#include "test_support.h"

namespace fringe {
namespace {

decode::LensModel smallLens() {
  decode::LensModel lens;
  lens.width = 160;
  lens.height = 120;
  lens.fx = lens.fy = 200.0;
  lens.cx = 79.5;
  lens.cy = 59.5;
  return lens;
}

// NaN everywhere but a block of pixels [x0, x1) x [y0, y1) at depth z, texture `grey`.
decode::SharedDepthFrame blockFrame(uint64_t sequence, int x0, int x1, int y0, int y1, float z,
                                    uint8_t grey) {
  static decode::DepthFramePool pool(8,
                                     [](std::size_t) { return decode::makeDepthFrame(160, 120); });
  auto handle = pool.acquire();
  EXPECT_TRUE(handle.has_value());
  decode::DepthFrame& f = **handle;
  f.sequence = sequence;
  for (int y = 0; y < 120; ++y) {
    for (int x = 0; x < 160; ++x) {
      const bool in = x >= x0 && x < x1 && y >= y0 && y < y1;
      f.depth.at(x, y) = in ? z : NAN;
      f.confidence.at(x, y) = in ? 1.0f : 0.0f;
      f.texture.at(x, y) = grey;
    }
  }
  return std::move(*handle).share();
}

std::string artifact(const std::string& name) {
  const std::string dir = std::string(FRINGE_SOURCE_DIR) + "/build/test-artifacts";
  std::filesystem::create_directories(dir);
  return dir + "/" + name;
}

struct Rgb {
  int r, g, b;
};
Rgb pixel(const Image<uint8_t>& rgb, int x, int y) {
  return {rgb.at(3 * x, y), rgb.at(3 * x + 1, y), rgb.at(3 * x + 2, y)};
}

class Preview : public ::testing::Test {
 protected:
  void SetUp() override {
    auto display = test::ensureDisplay();
    ASSERT_TRUE(display.isOk()) << display.status().message();
  }
};

TEST_F(Preview, PointsLandWhereTheCameraSawThemInTheirColours) {
  render::PreviewOptions options;
  options.visible = false;
  options.decimation = 1;
  options.point_size = 1;
  options.z_min_mm = 500;
  options.z_max_mm = 1100;
  auto window = render::PreviewWindow::open(smallLens(), options);
  ASSERT_TRUE(window.isOk()) << window.status().message();
  (*window)->show(blockFrame(1, 90, 130, 60, 100, 800.0f, 200), {});
  int w = 0, h = 0;
  Image<uint8_t> rgb = (*window)->readPixels(&w, &h);
  ASSERT_EQ(w, 160);
  ASSERT_EQ(h, 120);
  // Texture colour exactly on the block's pixels; background on every pixel around it.
  uint64_t lit = 0, wrong_inside = 0, wrong_outside = 0;
  const Rgb background = pixel(rgb, 150, 115);
  for (int y = 40; y < 120; ++y) {  // below the HUD's panel
    for (int x = 0; x < 160; ++x) {
      const Rgb p = pixel(rgb, x, y);
      const bool in = x >= 90 && x < 130 && y >= 60 && y < 100;
      if (in) {
        lit += p.r == 200 && p.g == 200 && p.b == 200;
        wrong_inside += !(p.r == 200 && p.g == 200 && p.b == 200);
      } else {
        wrong_outside += !(p.r == background.r && p.g == background.g && p.b == background.b);
      }
    }
  }
  EXPECT_EQ(lit, 40u * 40u);
  EXPECT_EQ(wrong_inside, 0u);
  EXPECT_EQ(wrong_outside, 0u);
  EXPECT_LT(background.r, 40) << "the background is dark";
  ASSERT_TRUE(io::writePng8(artifact("preview-texture.png"), rgb.cview(), w, 3).isOk());

  // The depth colour map: 800 mm in 500..1100 is t = 0.5, green.
  (*window)->setColourMode(render::ColourMode::kDepth);
  rgb = (*window)->readPixels(&w, &h);
  const Rgb c = pixel(rgb, 110, 80);
  EXPECT_EQ(c.r, 0);
  EXPECT_EQ(c.g, 255);
  EXPECT_EQ(c.b, 0);
  // Confidence 1 is the map's far end, red.
  (*window)->setColourMode(render::ColourMode::kConfidence);
  rgb = (*window)->readPixels(&w, &h);
  const Rgb k = pixel(rgb, 110, 80);
  EXPECT_EQ(k.r, 255);
  EXPECT_EQ(k.g, 0);
  EXPECT_EQ(k.b, 0);
  // Orbiting moves the block off its camera pixels (the view changed), reset brings it back.
  (*window)->camera().rotate(200, 0);
  rgb = (*window)->readPixels(&w, &h);
  EXPECT_NE(pixel(rgb, 110, 80).r, 255);
  (*window)->camera().reset(800);
  rgb = (*window)->readPixels(&w, &h);
  EXPECT_EQ(pixel(rgb, 110, 80).r, 255);
  ASSERT_TRUE(io::writePng8(artifact("preview-confidence.png"), rgb.cview(), w, 3).isOk());
}

TEST(ModelFraming, KeepsCameraCloudsWhereTheCameraSawThemAndCentresOthers) {
  // A cloud in camera coordinates: kept as it is, every point inside the window, the widest
  // one at the 90 % margin.
  std::vector<Eigen::Vector3f> cloud = {{-100, 0, 1000}, {50, 40, 900}, {0, -30, 1200}};
  render::ModelFraming f = render::frameModel(cloud, 400, 300);
  EXPECT_TRUE(f.offset.isZero());
  EXPECT_TRUE(f.rotation.isIdentity());
  double widest = 0;
  for (const auto& p : cloud) {
    const Eigen::Vector2d px = f.lens.project(p.cast<double>());
    EXPECT_GE(px.x(), 0.0);
    EXPECT_LT(px.x(), 400.0);
    EXPECT_GE(px.y(), 0.0);
    EXPECT_LT(px.y(), 300.0);
    widest = std::max(widest, std::fabs(px.x() - f.lens.cx) / 200.0);
  }
  EXPECT_NEAR(widest, 0.9, 1e-3);
  EXPECT_GT(f.z_max, f.z_min);

  // A model about its origin in OpenGL's convention (y up): turned to y down, centred, the
  // bulk inside the window, its top at the top.
  std::vector<Eigen::Vector3f> box;
  for (int i = 0; i < 8; ++i)
    box.emplace_back(i & 1 ? 1.0f : -1.0f, i & 2 ? 3.0f : -1.0f, i & 4 ? 0.5f : -0.5f);
  f = render::frameModel(box, 400, 300);
  EXPECT_FALSE(f.rotation.isIdentity());
  const Eigen::Vector3f centre = f.rotation * Eigen::Vector3f(0, 1, 0) + f.offset;
  const Eigen::Vector2d c = f.lens.project(centre.cast<double>());
  EXPECT_NEAR(c.x(), f.lens.cx, 1e-3);
  EXPECT_NEAR(c.y(), f.lens.cy, 1e-3);
  const Eigen::Vector3f top = f.rotation * Eigen::Vector3f(0, 3, 0.5f) + f.offset;
  EXPECT_LT(f.lens.project(top.cast<double>()).y(), c.y()) << "y up in the file is up on screen";
  for (const auto& p : box) {
    const Eigen::Vector3f q = f.rotation * p + f.offset;
    ASSERT_GT(q.z(), 0.0f);
    const Eigen::Vector2d px = f.lens.project(q.cast<double>());
    EXPECT_GE(px.y(), -1.0);
    EXPECT_LE(px.y(), 300.0);
  }
}

TEST_F(Preview, AModelFileIsDrawnAtItsProjectionInItsColours) {
  // Three coloured 5x5 patches of points in camera coordinates, written as Fringe's PLY and
  // read back the way `fringe view` does.
  test::TempDir dir;
  std::vector<decode::CloudPoint> points;
  const struct {
    float x, y, z;
    uint8_t r, g, b;
  } patches[] = {{-60, -20, 800, 255, 0, 0}, {0, 0, 700, 0, 255, 0}, {70, 30, 900, 0, 0, 255}};
  for (const auto& c : patches)
    for (int j = -2; j <= 2; ++j)
      for (int i = -2; i <= 2; ++i)
        points.push_back({c.x + 0.5f * float(i), c.y + 0.5f * float(j), c.z, c.r, c.g, c.b, 0});
  ASSERT_TRUE(io::writePly(dir.file("patches.ply"), points.data(), points.size()).isOk());
  auto model = io::readModel(dir.file("patches.ply"));
  ASSERT_TRUE(model) << model.status().message();
  const render::ModelFraming framing = render::frameModel(model->positions, 320, 240);
  render::PreviewOptions options;
  options.visible = false;
  options.point_size = 4;  // solid patches: each point covers the gaps to its neighbours
  options.z_min_mm = framing.z_min;
  options.z_max_mm = framing.z_max;
  auto window = render::PreviewWindow::open(framing.lens, options);
  ASSERT_TRUE(window.isOk()) << window.status().message();
  (*window)->showModel(std::make_shared<const io::Model>(std::move(model.value())), framing);
  int w = 0, h = 0;
  Image<uint8_t> rgb = (*window)->readPixels(&w, &h);
  ASSERT_EQ(w, 320);
  ASSERT_EQ(h, 240);
  ASSERT_TRUE(io::writePng8(artifact("view-model.png"), rgb.cview(), w, 3).isOk());
  const Rgb background = pixel(rgb, 310, 230);
  uint64_t coloured = 0;
  for (const auto& c : patches) {
    const Eigen::Vector2d px = framing.lens.project(Eigen::Vector3d(c.x, c.y, c.z));
    const Rgb p = pixel(rgb, int(std::lround(px.x())), int(std::lround(px.y())));
    EXPECT_EQ(p.r, c.r) << px.transpose();
    EXPECT_EQ(p.g, c.g);
    EXPECT_EQ(p.b, c.b);
  }
  for (int y = 40; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const Rgb p = pixel(rgb, x, y);
      coloured += !(p.r == background.r && p.g == background.g && p.b == background.b);
    }
  // Each patch spans a few pixels at these depths; nothing else is drawn.
  EXPECT_GT(coloured, 3u * 9u);
  EXPECT_LT(coloured, 3u * 100u);
  // The depth colour map over the model's own depth range: the nearest patch is blue.
  (*window)->setColourMode(render::ColourMode::kDepth);
  rgb = (*window)->readPixels(&w, &h);
  const Eigen::Vector2d near_px = framing.lens.project(Eigen::Vector3d(0, 0, 700));
  const Rgb n = pixel(rgb, int(std::lround(near_px.x())), int(std::lround(near_px.y())));
  EXPECT_EQ(n.b, 255);
  EXPECT_EQ(n.r, 0);
}

TEST_F(Preview, FringeViewShowsPlyAndTexturedObjAndRejectsBadFiles) {
  test::TempDir dir;
  // A textured grid mesh, as `fringe decode` writes it: a flat square, texture white.
  Image<float> depth(40, 40);
  Image<uint8_t> texture(40, 40);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x) {
      depth.at(x, y) = 100.0f;
      texture.at(x, y) = 255;
    }
  ASSERT_TRUE(io::writePng8(dir.file("texture.png"), texture.cview(), 40, 1).isOk());
  ASSERT_TRUE(io::writeObjGridMesh(dir.file("mesh.obj"), depth.cview(), 10.0f, "texture.png"));
  const std::string shot = dir.file("shot.png");
  const auto run = test::runFringe(
      {"view", dir.file("mesh.obj"), "--preview-mesh", "--size", "320x240", "--screenshot", shot});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("1600 points, 3042 triangles"), std::string::npos) << run.out;
  auto image = io::loadImage(shot);
  ASSERT_TRUE(image) << image.status().message();
  ASSERT_EQ(image->width, 320);
  // The square is centred and drawn in its texture's white.
  const uint8_t* centre = &image->rgb.at(3 * 160, 120);
  EXPECT_EQ(centre[0], 255);
  EXPECT_EQ(centre[1], 255);
  EXPECT_EQ(centre[2], 255);
  std::filesystem::copy_file(shot, artifact("view-obj.png"),
                             std::filesystem::copy_options::overwrite_existing);

  std::ofstream(dir.file("bad.ply"))
      << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
         "property float y\nproperty float z\nend_header\n1 2 3\n";
  const struct {
    std::vector<std::string> args;
    std::string expected;
  } bad[] = {
      {{dir.file("bad.ply")}, "vertex 1 is truncated"},
      {{dir.file("missing.ply")}, "cannot open"},
      {{dir.file("mesh.obj"), "--no-preview"}, "needs its window"},
      {{dir.file("mesh.obj"), "--size", "3x3"}, "--size takes WxH"},
  };
  for (const auto& b : bad) {
    std::vector<std::string> args = {"view"};
    args.insert(args.end(), b.args.begin(), b.args.end());
    args.insert(args.end(), {"--screenshot", shot});
    const auto r = test::runFringe(args);
    EXPECT_EQ(r.exit_code, 2) << b.expected << ": " << r.err;
    EXPECT_NE(r.err.find(b.expected), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

TEST_F(Preview, TheGridMeshFillsTheSurfaceAndLeavesOcclusionEdgesOpen) {
  render::PreviewOptions options;
  options.visible = false;
  options.decimation = 2;
  options.point_size = 1;  // as points, every other pixel would stay dark: the mesh fills them
  options.geometry = render::Geometry::kMesh;
  options.z_min_mm = 500;
  options.z_max_mm = 1100;
  auto window = render::PreviewWindow::open(smallLens(), options);
  ASSERT_TRUE(window.isOk()) << window.status().message();
  // Two blocks side by side at very different depths: each is filled, the jump between them is
  // not bridged.
  decode::SharedDepthFrame frame = blockFrame(1, 60, 100, 50, 90, 800.0f, 210);
  auto& f = const_cast<decode::DepthFrame&>(*frame);
  for (int y = 50; y < 90; ++y)
    for (int x = 100; x < 140; ++x) f.depth.at(x, y) = 1000.0f;
  (*window)->show(frame, {});
  int w = 0, h = 0;
  const Image<uint8_t> rgb = (*window)->readPixels(&w, &h);
  uint64_t filled = 0, total = 0;
  for (int y = 52; y < 87; ++y) {
    for (int x = 62; x < 97; ++x) {  // inside the near block, clear of its border
      ++total;
      filled += pixel(rgb, x, y).r == 210;
    }
  }
  EXPECT_EQ(filled, total) << "a mesh has no gaps between its nodes, even decimated";
  const Rgb background = pixel(rgb, 150, 115);
  uint64_t bridged = 0;
  for (int y = 52; y < 87; ++y) {
    const Rgb p = pixel(rgb, 99, y);  // between the last near node (98) and the first far (100)
    bridged += !(p.r == background.r && p.g == background.g && p.b == background.b);
  }
  EXPECT_EQ(bridged, 0u) << "a 200 mm jump is an occlusion edge, left open";
  ASSERT_TRUE(io::writePng8(artifact("preview-mesh.png"), rgb.cview(), w, 3).isOk());
}

TEST_F(Preview, KeepsUpWithA60FpsProducerBySkippingFramesNeverBlockingIt) {
  render::PreviewOptions options;
  options.visible = false;
  auto window = render::PreviewWindow::open(smallLens(), options);
  ASSERT_TRUE(window.isOk()) << window.status().message();
  std::mutex slot_mutex;
  decode::SharedDepthFrame slot;
  std::atomic<bool> done{false};
  std::atomic<uint64_t> produced{0};
  double worst_publish_ms = 0;
  std::thread producer([&] {
    const auto start = std::chrono::steady_clock::now();
    for (uint64_t i = 0; i < 120; ++i) {
      std::this_thread::sleep_until(start + std::chrono::microseconds(16667 * i));
      decode::SharedDepthFrame f =
          blockFrame(i, int(i % 100), int(i % 100) + 40, 30, 90, 800.0f, 180);
      const auto t0 = std::chrono::steady_clock::now();
      decode::SharedDepthFrame old;
      {
        std::lock_guard<std::mutex> lock(slot_mutex);
        old = std::exchange(slot, std::move(f));
      }
      worst_publish_ms = std::max(
          worst_publish_ms,
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      produced.store(i + 1);
    }
    done.store(true);
  });
  uint64_t shows = 0;
  while (!done.load()) {
    decode::SharedDepthFrame latest;
    {
      std::lock_guard<std::mutex> lock(slot_mutex);
      latest = slot;
    }
    (*window)->show(latest, {"frame " + std::to_string(latest ? latest->sequence : 0)});
    ++shows;
    std::this_thread::sleep_for(std::chrono::milliseconds(25));  // a preview slower than 60 fps
  }
  producer.join();
  (*window)->show(slot, {});
  const render::PreviewStats& s = (*window)->stats();
  EXPECT_EQ(s.last_sequence, 119u);
  EXPECT_EQ(s.drawn + s.skipped, s.last_sequence - s.first_sequence + 1)
      << "every frame from the first drawn either drawn or counted as skipped";
  EXPECT_GT(s.skipped, 0u) << "a preview at ~35 fps skips";
  EXPECT_LT(worst_publish_ms, 5.0) << "the producer never waited for the preview";
  std::printf(
      "preview vs 60 fps producer: 120 produced, %llu drawn, %llu skipped, worst publish "
      "%.3f ms, last draw %.2f ms\n",
      static_cast<unsigned long long>(s.drawn), static_cast<unsigned long long>(s.skipped),
      worst_publish_ms, s.last_frame_ms);
}

// Three phase-shifted fringe patterns plus a ramp, at w x h: every pixel value matters.
std::vector<Image<uint8_t>> fringePatterns(int w, int h) {
  std::vector<Image<uint8_t>> out;
  for (int k = 0; k < 3; ++k) {
    Image<uint8_t> img(w, h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        img.at(x, y) = uint8_t(
            std::lround(127.5 + 127.5 * std::cos(2 * M_PI * x / 20.0 + 2 * M_PI * k / 3.0)));
    out.push_back(std::move(img));
  }
  out.push_back(render::testScreen(render::TestScreen::kGreyRamp, w, h));
  return out;
}

uint64_t differingPixels(const Image<uint8_t>& a, const Image<uint8_t>& b) {
  if (a.width() != b.width() || a.height() != b.height()) return UINT64_MAX;
  uint64_t n = 0;
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x) n += a.at(x, y) != b.at(x, y);
  return n;
}

TEST_F(Preview, TheProjectorShowsEachPatternsExactPixelsInSequence) {
  auto monitors = render::listMonitors();
  ASSERT_TRUE(monitors.isOk()) << monitors.status().message();
  ASSERT_GE(monitors->size(), 1u);
  const render::MonitorInfo& m = monitors->front();
  // Fullscreen on monitor 0 at its native size, as on a real projector.
  const auto patterns = fringePatterns(m.width, m.height);
  render::ProjectorOptions options;
  options.monitor = 0;
  sync::FlipTimeline timeline(64);
  options.timeline = &timeline;
  auto projector = render::ProjectorWindow::open(patterns, options);
  ASSERT_TRUE(projector.isOk()) << projector.status().message();
  ASSERT_EQ((*projector)->width(), m.width);
  ASSERT_EQ((*projector)->height(), m.height);
  std::vector<int> order;
  uint64_t wrong = 0;
  ASSERT_TRUE((*projector)
                  ->run(8,
                        [&](const render::Flip& f) {
                          order.push_back(f.pattern);
                          wrong += differingPixels((*projector)->readBack(),
                                                   patterns[std::size_t(f.pattern)]);
                        })
                  .isOk());
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2, 3, 0, 1, 2, 3})) << "one pattern per flip, in order";
  EXPECT_EQ(wrong, 0u) << "every pixel of every pattern, exactly";
  const render::ProjectorStats& s = (*projector)->stats();
  EXPECT_EQ(s.flips, 8u);
  // Every flip reached sync/'s timeline: frame, pattern and a flip time after the one before.
  std::vector<sync::ProjectorFlip> published;
  published.reserve(16);
  EXPECT_EQ(timeline.readSince(0, published), 0u);
  ASSERT_EQ(published.size(), 8u);
  for (std::size_t k = 0; k < published.size(); ++k) {
    EXPECT_EQ(published[k].frame, k);
    EXPECT_EQ(published[k].pattern, order[k]);
    if (k > 0) {
      EXPECT_GT(published[k].time, published[k - 1].time);
    }
  }
  std::printf(
      "projector on %s (%dx%d @ %d Hz): 8 flips, every pattern pixel-exact, %llu missed "
      "vsyncs, %llu flips faster than the refresh (a display that does not throttle "
      "swaps)\n",
      m.name.c_str(), m.width, m.height, m.refresh_hz,
      static_cast<unsigned long long>(s.missed_vsyncs),
      static_cast<unsigned long long>(s.early_flips));
  // A monitor that does not exist is a clear error.
  options.monitor = 7;
  auto missing = render::ProjectorWindow::open(patterns, options);
  ASSERT_FALSE(missing.isOk());
  EXPECT_NE(missing.status().message().find("there is no monitor 7"), std::string::npos);
}

// The sync patch for a photodiode: white on even flips, black on odd ones, the pattern
// everywhere else.
TEST_F(Preview, TheSyncPatchTogglesWithEveryFlip) {
  const auto patterns = fringePatterns(64, 48);
  render::ProjectorOptions options;
  options.fullscreen = false;
  options.sync_patch = 8;
  auto projector = render::ProjectorWindow::open(patterns, options);
  ASSERT_TRUE(projector.isOk()) << projector.status().message();
  std::vector<int> patch;
  uint64_t elsewhere_wrong = 0;
  ASSERT_TRUE((*projector)
                  ->run(6,
                        [&](const render::Flip& f) {
                          const Image<uint8_t> shown = (*projector)->readBack();
                          patch.push_back(shown.at(3, 3));
                          EXPECT_EQ(shown.at(7, 7), shown.at(0, 0)) << "the patch is 8 px";
                          const auto& p = patterns[std::size_t(f.pattern)];
                          for (int y = 0; y < 48; ++y)
                            for (int x = 0; x < 64; ++x)
                              if (x >= 8 || y >= 8) elsewhere_wrong += shown.at(x, y) != p.at(x, y);
                        })
                  .isOk());
  EXPECT_EQ(patch, (std::vector<int>{255, 0, 255, 0, 255, 0}));
  EXPECT_EQ(elsewhere_wrong, 0u);
}

TEST_F(Preview, FringeProjectHoldsEachPatternAndLogsEveryFlip) {
  test::TempDir dir;
  const auto patterns =
      test::runFringe({"patterns", "-o", dir.file("p"), "--width", "64", "--height", "48"});
  ASSERT_EQ(patterns.exit_code, 0) << patterns.err;
  const auto run =
      test::runFringe({"project", "--patterns", dir.file("p"), "--windowed", "64x48", "--flips",
                       "12", "--hold", "2", "--flip-log", dir.file("flips.csv")});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("3 patterns at 64x48, each for 2 vsyncs"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("12 flips"), std::string::npos) << run.out;
  std::ifstream csv(dir.file("flips.csv"));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "frame,pattern,time_ns,missed");
  std::vector<int> order;
  long long last_time = 0;
  uint64_t frame = 0;
  while (std::getline(csv, line)) {
    unsigned long long f = 0;
    int pattern = 0, missed = 0;
    long long t = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%llu,%d,%lld,%d", &f, &pattern, &t, &missed), 4) << line;
    EXPECT_EQ(f, frame++);
    EXPECT_GT(t, last_time);
    last_time = t;
    order.push_back(pattern);
  }
  EXPECT_EQ(order, (std::vector<int>{0, 0, 1, 1, 2, 2, 0, 0, 1, 1, 2, 2}));

  const auto monitors = test::runFringe({"monitors"});
  ASSERT_EQ(monitors.exit_code, 0) << monitors.err;
  EXPECT_NE(monitors.out.find("0  "), std::string::npos) << monitors.out;
  EXPECT_NE(monitors.out.find("primary"), std::string::npos) << monitors.out;

  // Bad input: one line each, exit 2.
  std::filesystem::create_directories(dir.file("empty"));
  std::filesystem::create_directories(dir.file("mixed"));
  std::filesystem::copy_file(dir.file("p/i1.png"), dir.file("mixed/a.png"));
  ASSERT_EQ(test::runFringe({"patterns", "-o", dir.file("q"), "--width", "32", "--height", "16"})
                .exit_code,
            0);
  std::filesystem::copy_file(dir.file("q/i1.png"), dir.file("mixed/b.png"));
  const struct {
    std::vector<std::string> args;
    std::string expected;
  } bad[] = {
      {{"--patterns", dir.file("empty")}, "holds no images"},
      {{"--patterns", dir.file("nowhere")}, "cannot read"},
      {{"--patterns", dir.file("mixed")}, "not all the same size"},
      {{"--patterns", dir.file("p"), "--hold", "0"}, "--hold"},
      {{"--patterns", dir.file("p"), "--projector-monitor", "9"}, "there is no monitor 9"},
      {{"--test-screen", "purple"}, "--test-screen"},
      {{}, "give --patterns DIR or --test-screen"},
  };
  for (const auto& b : bad) {
    std::vector<std::string> args = {"project", "--flips", "1"};
    args.insert(args.end(), b.args.begin(), b.args.end());
    const auto r = test::runFringe(args);
    EXPECT_EQ(r.exit_code, 2) << b.expected << ": " << r.err;
    EXPECT_NE(r.err.find(b.expected), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

TEST(TestScreens, AreWhatTheirNamesSay) {
  const auto ramp = render::testScreen(render::TestScreen::kGreyRamp, 160, 10);
  EXPECT_EQ(ramp.at(0, 5), 0);
  EXPECT_EQ(ramp.at(159, 5), 255);
  EXPECT_EQ(ramp.at(10 * 7 + 3, 5), 119);  // band 7: round(255 * 7 / 15)
  const auto chart = render::testScreen(render::TestScreen::kFocusChart, 64, 64);
  EXPECT_EQ(chart.at(0, 30), 255);
  EXPECT_NE(chart.at(30, 30), chart.at(31, 30));
  EXPECT_EQ(render::testScreen(render::TestScreen::kWhite, 4, 4).at(2, 2), 255);
  EXPECT_EQ(render::testScreen(render::TestScreen::kBlack, 4, 4).at(2, 2), 0);
}

// Runs `fringe demo --preview` in the background; returns its pid.
pid_t startPreviewDemo(const std::string& out) {
  const pid_t child = fork();
  if (child == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    dup2(devnull, 1);
    execl(FRINGE_BINARY, "fringe", "demo", "-o", out.c_str(), "--seconds", "60", "--size",
          "320x240", "--loop", "12", "--no-write", "--preview", "--quiet",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  return child;
}

nlohmann::json summaryOf(const std::string& dir) {
  return nlohmann::json::parse(std::ifstream(dir + "/summary.json"), nullptr, false);
}

TEST_F(Preview, TheDemoStopsCleanlyWhenItsWindowIsClosedOrInterrupted) {
  test::TempDir dir;
  // Q in the window (a real key press through the X server's XTEST extension).
  const std::string out = dir.file("closed");
  pid_t child = startPreviewDemo(out);
  ASSERT_GT(child, 0);
  const std::string window =
      test::shellOutput("timeout 30 xdotool search --sync --name 'Fringe preview' | head -1");
  ASSERT_FALSE(window.empty()) << "the preview window never appeared (is xdotool installed?)";
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  test::shellOutput("xdotool windowfocus --sync " + window + " key q");
  auto t0 = std::chrono::steady_clock::now();
  int status = 0;
  // Wait at most 5 s (then stop it: the assertions below report the failure).
  while (waitpid(child, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(5)) {
      kill(child, SIGKILL);
      waitpid(child, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(seconds, 2.0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  auto summary = summaryOf(out);
  ASSERT_FALSE(summary.is_discarded());
  EXPECT_EQ(summary["stop_reason"], "preview window closed");
  EXPECT_TRUE(summary["accounts_for_every_frame"].get<bool>());
  std::printf("preview closed with Q: exited in %.2f s, %llu depth frames, every frame accounted\n",
              seconds,
              static_cast<unsigned long long>(summary["depth_frames_out"].get<uint64_t>()));

  // SIGINT with the window open.
  const std::string out2 = dir.file("interrupted");
  child = startPreviewDemo(out2);
  ASSERT_FALSE(
      test::shellOutput("timeout 30 xdotool search --sync --name 'Fringe preview' | head -1")
          .empty());
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  t0 = std::chrono::steady_clock::now();
  kill(child, SIGINT);
  waitpid(child, &status, 0);
  seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(seconds, 2.0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  summary = summaryOf(out2);
  ASSERT_FALSE(summary.is_discarded());
  EXPECT_EQ(summary["stop_reason"], "interrupted (SIGINT)");
  std::printf("preview + SIGINT: exited in %.2f s with 130\n", seconds);
}

}  // namespace
}  // namespace fringe
