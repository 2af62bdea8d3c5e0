// Calibration model and file: distortion inverse, triangulation against ray-ray and the
// projection it inverts, YAML round trip, and every malformed-file case with its message.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "fringe/capture/scene.h"
#include "fringe/decode/calibration.h"
#include "fringe/decode/triangulation.h"
#include "fringe/io/calibration_file.h"
#include "test_support.h"

namespace fringe {
namespace {

using decode::RigCalibration;

TEST(Lens, UndistortInvertsDistortAcrossTheImage) {
  const RigCalibration rig = decode::defaultVirtualRig();
  for (const auto* lens : {&rig.camera, &rig.projector}) {
    for (double y = 0; y < lens->height; y += lens->height / 7.0) {
      for (double x = 0; x < lens->width; x += lens->width / 9.0) {
        const Eigen::Vector2d n = lens->pixelToNormalised({x, y});
        EXPECT_LT((lens->normalisedToPixel(n) - Eigen::Vector2d(x, y)).norm(), 1e-8);
      }
    }
  }
}

TEST(Triangulation, RecoversTheDepthThatLitThePixel) {
  const RigCalibration rig = decode::defaultVirtualRig();
  for (auto axis : {decode::FringeOrientation::kVertical, decode::FringeOrientation::kHorizontal}) {
    decode::Triangulator t;
    const Status s = t.prepare(rig, axis);
    if (axis == decode::FringeOrientation::kHorizontal) {
      // A horizontal baseline leaves projector rows nearly constant along the epipolar lines.
      EXPECT_FALSE(s.isOk());
      EXPECT_NE(s.message().find("vertical fringes"), std::string::npos) << s.message();
      continue;
    }
    ASSERT_TRUE(s.isOk()) << s.message();
    double worst = 0;
    for (int y = 10; y < rig.camera.height; y += 97) {
      for (int x = 10; x < rig.camera.width; x += 101) {
        for (double z : {500.0, 1000.0, 1500.0}) {
          const double u = t.coordinateAtDepth(x, y, z);
          if (u < 0 || u > rig.projector.width - 1) continue;
          worst = std::max(worst, std::fabs(double(t.depthAt(x, y, float(u))) - z));
        }
      }
    }
    EXPECT_LT(worst, 0.02) << "mm, float coordinates, exact projector distortion";
  }
  // Ray-ray agrees where both projector coordinates are known.
  const Eigen::Vector3d point(40.0, -30.0, 900.0);
  const Eigen::Vector2d cam = rig.camera.project(point);
  const Eigen::Vector2d proj = rig.projector.project(rig.R * point + rig.T);
  EXPECT_LT((decode::triangulateRayRay(rig, cam, proj) - point).norm(), 1e-6);
}

TEST(CalibrationFile, RoundTripsEveryField) {
  test::TempDir dir;
  RigCalibration rig = decode::defaultVirtualRig();
  rig.response.gamma = 2.2;
  rig.response.levels = {0.0, 0.5, 1.0};
  rig.response.response = {0.0, 0.2, 1.0};
  ASSERT_TRUE(io::writeCalibration(dir.file("calib.yml"), rig).isOk());
  auto back = io::readCalibration(dir.file("calib.yml"));
  ASSERT_TRUE(back.isOk()) << back.status().message();
  EXPECT_EQ(back->camera.width, 1280);
  EXPECT_EQ(back->projector.height, 800);
  EXPECT_DOUBLE_EQ(back->camera.fx, rig.camera.fx);
  EXPECT_DOUBLE_EQ(back->camera.distortion[3], rig.camera.distortion[3]);
  EXPECT_LT((back->R - rig.R).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((back->T - rig.T).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_DOUBLE_EQ(back->response.gamma, 2.2);
  EXPECT_EQ(back->response.response, rig.response.response);
}

// Writes the default calibration, applies `edit` to its text, and reads it back.
Status readEdited(const std::function<void(std::string&)>& edit) {
  test::TempDir dir;
  EXPECT_TRUE(io::writeCalibration(dir.file("c.yml"), decode::defaultVirtualRig()).isOk());
  std::ifstream in(dir.file("c.yml"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  edit(text);
  std::ofstream(dir.file("c.yml")) << text;
  return io::readCalibration(dir.file("c.yml")).status();
}

void replaceOnce(std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
}

TEST(CalibrationFile, EveryMalformedFileIsNamed) {
  struct Bad {
    const char* what;
    std::function<void(std::string&)> edit;
    const char* message;
  };
  const std::vector<Bad> cases = {
      {"missing key", [](std::string& t) { replaceOnce(t, "projector_width", "projector_wide"); },
       "missing key projector_width"},
      {"NaN", [](std::string& t) { replaceOnce(t, "data: [ 1600.", "data: [ .nan"); },
       "camera matrix fx is not finite"},
      {"negative focal", [](std::string& t) { replaceOnce(t, "data: [ 1600.", "data: [ -1600."); },
       "focal length fx -1600 must be positive"},
      {"R not orthonormal",
       [](std::string& t) {
         const auto data = t.find("data: [ ", t.find("\nR: "));
         ASSERT_NE(data, std::string::npos);
         const auto begin = data + 8;
         t.replace(begin, t.find(',', begin) - begin, "2.5");
       },
       "R is not orthonormal"},
      {"truncated", [](std::string& t) { t.resize(t.size() / 3); }, "calibration file"},
      {"wrong shape",
       [](std::string& t) {
         replaceOnce(t, "camera_distortion: !!opencv-matrix\n   rows: 1\n   cols: 5",
                     "camera_distortion: !!opencv-matrix\n   rows: 1\n   cols: 4");
       },
       "calibration file"},
  };
  for (const Bad& b : cases) {
    SCOPED_TRACE(b.what);
    const Status s = readEdited(b.edit);
    EXPECT_EQ(s.code(), ErrorCode::kBadInput);
    EXPECT_NE(s.message().find(b.message), std::string::npos) << s.message();
    EXPECT_EQ(s.message().find('\n'), std::string::npos) << "one line";
  }
  EXPECT_EQ(io::readCalibration("/nonexistent/calib.yml").status().code(), ErrorCode::kNotFound);
  const auto sizes = decode::defaultVirtualRig().checkImageSize(640, 480);
  ASSERT_FALSE(sizes.empty());
  EXPECT_NE(sizes.back().find("calibration is for a 1280x1024 camera but the images are 640x480"),
            std::string::npos);
}

TEST(SceneMeshes, AMeshFileIsReadOnceAndPosedForEveryFrame) {
  // A 200 mm square of two triangles in its own plane z = 0, placed 1 m out and moving 10 mm
  // per frame towards the camera.
  test::TempDir dir;
  const std::string obj = dir.file("square.obj");
  std::ofstream(obj)
      << "v -100 -100 0\nv 100 -100 0\nv 100 100 0\nv -100 100 0\nf 1 2 3\nf 1 3 4\n";
  auto spec = capture::parseSceneSpec("mesh file=" + obj + " at=0,0,1000 vel=0,0,-10");
  ASSERT_TRUE(spec.isOk()) << spec.status().message();
  auto meshes = capture::Scene::loadMeshes(*spec);
  ASSERT_TRUE(meshes.isOk()) << meshes.status().message();
  // Posing never goes back to the file: frames after it is gone still hit the mesh.
  std::filesystem::remove(obj);
  for (int frame : {0, 3, 7}) {
    SCOPED_TRACE(frame);
    const auto scene = capture::Scene::pose(*spec, *meshes.value(), frame);
    capture::Hit hit;
    ASSERT_TRUE(
        scene->intersect({Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ()}, 0.0, 1e9, &hit));
    EXPECT_NEAR(hit.t, 1000.0 - 10.0 * frame, 1e-6);
  }
  // A file that cannot be read fails the load, naming it.
  auto missing = capture::Scene::loadMeshes(*spec);
  ASSERT_FALSE(missing.isOk());
  EXPECT_NE(missing.status().message().find("square.obj"), std::string::npos)
      << missing.status().message();
}

TEST(SceneSpec, ParsesShapesAndNamesEveryMistake) {
  auto ok = capture::parseSceneSpec(
      "plane at=0,0,1300 # wall\nsphere r=150 at=-150,-20,950 albedo=0.9; steps size=1,2,3 count=4 "
      "vel=1,0,0 spin=0,1,0");
  ASSERT_TRUE(ok.isOk()) << ok.status().message();
  EXPECT_EQ(ok->objects.size(), 3u);
  EXPECT_EQ(ok->objects[2].step_count, 4);
  for (const auto& [spec, message] : std::vector<std::pair<std::string, std::string>>{
           {"cube size=1,1,1", "unknown shape 'cube'"},
           {"sphere r=-3", "r must be one positive number"},
           {"plane at=1,2", "at needs 3 numbers"},
           {"plane albedo=2", "albedo must be one number in 0..1"},
           {"sphere r=10 colour=red", "is not a number list"},
           {"box size=10,10,10 wobble=3", "unknown key 'wobble'"},
           {"mesh scale=2", "mesh needs file=PATH"},
           {"", "no objects"}}) {
    const auto parsed = capture::parseSceneSpec(spec);
    ASSERT_FALSE(parsed.isOk()) << spec;
    EXPECT_NE(parsed.status().message().find(message), std::string::npos)
        << parsed.status().message();
  }
}

}  // namespace
}  // namespace fringe
