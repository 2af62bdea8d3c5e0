// The PLY/OBJ model reader against files of every supported flavour: Fringe's own writers read
// back exactly, hand-built PLY (ascii, both binary byte orders, unknown elements) and OBJ files
// (colours, texture references, negative indices), textures sampled per vertex, and one
// bad-input table where every case names what is wrong.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "fringe/io/model_file.h"
#include "fringe/io/writers.h"
#include "test_support.h"

namespace fringe::io {
namespace {

Result<Model> parse(const std::string& text, const std::string& dir = "") {
  std::istringstream in(text);
  return parseModel(in, "model.ply", dir);
}

// Appends a scalar in big-endian byte order.
template <typename T>
void appendBigEndian(std::string& out, T value) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &value, sizeof(T));
  std::reverse(b, b + sizeof(T));
  out.append(reinterpret_cast<const char*>(b), sizeof(T));
}

TEST(ModelFile, ReadsFringesBinaryAndAsciiPlyBackExactly) {
  test::TempDir dir;
  std::vector<decode::CloudPoint> points;
  for (int i = 0; i < 500; ++i)
    points.push_back({float(i) * 0.25f - 7.0f, float(i % 17) * -1.5f, 400.0f + float(i), uint8_t(i),
                      uint8_t(3 * i), uint8_t(255 - i), 0});
  for (const bool ascii : {false, true}) {
    const std::string path = dir.file(ascii ? "a.ply" : "b.ply");
    ASSERT_TRUE(writePly(path, points.data(), points.size(), ascii).isOk());
    auto model = readModel(path);
    ASSERT_TRUE(model) << model.status().message();
    ASSERT_EQ(model->positions.size(), points.size());
    ASSERT_EQ(model->colours.size(), points.size());
    EXPECT_TRUE(model->triangles.empty());
    for (std::size_t i = 0; i < points.size(); ++i) {
      // ASCII PLY is written with enough digits for these values to come back exactly.
      EXPECT_FLOAT_EQ(model->positions[i].x(), points[i].x) << i;
      EXPECT_FLOAT_EQ(model->positions[i].y(), points[i].y) << i;
      EXPECT_FLOAT_EQ(model->positions[i].z(), points[i].z) << i;
      EXPECT_EQ(model->colours[i][0], points[i].r);
      EXPECT_EQ(model->colours[i][1], points[i].g);
      EXPECT_EQ(model->colours[i][2], points[i].b);
    }
  }
}

TEST(ModelFile, AsciiPlyWithFacesAndUnknownElements) {
  auto model = parse(
      "ply\nformat ascii 1.0\ncomment a quad and a triangle\nelement vertex 5\n"
      "property float x\nproperty float y\nproperty float z\nproperty float confidence\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "element face 2\nproperty list uchar int vertex_indices\nproperty uchar flags\n"
      "element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n"
      "0 0 10 0.5 255 0 0\n1 0 10 0.5 0 255 0\n1 1 10 0.5 0 0 255\n0 1 10 0.5 9 9 9\n"
      "2 2 20 0.1 1 2 3\n4 0 1 2 3 7\n3 2 3 4 0\n0 1\n");
  ASSERT_TRUE(model) << model.status().message();
  ASSERT_EQ(model->positions.size(), 5u);
  EXPECT_EQ(model->positions[4], Eigen::Vector3f(2, 2, 20));
  ASSERT_EQ(model->colours.size(), 5u);
  EXPECT_EQ(model->colours[2], (std::array<uint8_t, 3>{0, 0, 255}));
  ASSERT_EQ(model->triangles.size(), 3u);  // the quad fanned into two
  EXPECT_EQ(model->triangles[0], Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(model->triangles[1], Eigen::Vector3i(0, 2, 3));
  EXPECT_EQ(model->triangles[2], Eigen::Vector3i(2, 3, 4));
}

TEST(ModelFile, BigEndianPlyWithDoublesAndUnitColours) {
  std::string ply =
      "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\n"
      "property double y\nproperty double z\nproperty float red\nproperty float green\n"
      "property float blue\nproperty short extra\nelement face 1\n"
      "property list uint int vertex_indices\nend_header\n";
  const double xyz[3][3] = {{1.5, -2.25, 1000.125}, {3, 4, 5}, {-6, 7, 8}};
  for (const auto& v : xyz) {
    for (const double c : v) appendBigEndian(ply, c);
    appendBigEndian(ply, 1.0f);
    appendBigEndian(ply, 0.5f);
    appendBigEndian(ply, 0.0f);
    appendBigEndian(ply, int16_t(-3));
  }
  appendBigEndian(ply, uint32_t(3));
  for (const int32_t i : {2, 1, 0}) appendBigEndian(ply, i);
  auto model = parse(ply);
  ASSERT_TRUE(model) << model.status().message();
  ASSERT_EQ(model->positions.size(), 3u);
  EXPECT_EQ(model->positions[0], Eigen::Vector3f(1.5f, -2.25f, 1000.125f));
  EXPECT_EQ(model->positions[2], Eigen::Vector3f(-6, 7, 8));
  EXPECT_EQ(model->colours[1], (std::array<uint8_t, 3>{255, 128, 0}));
  ASSERT_EQ(model->triangles.size(), 1u);
  EXPECT_EQ(model->triangles[0], Eigen::Vector3i(2, 1, 0));
}

TEST(ModelFile, ObjWithVertexColoursAndEveryReferenceForm) {
  auto model = parse(
      "# comment\nv 0 0 1 1 0 0\nv 1 0 1 0 1 0\nv 1 1 1 0 0 1\nv 0 1 1 1 1 1\nvt 0 0\nvn 0 0 1\n"
      "f 1/1/1 2//1 3\nf -4 -2 -1\n");
  ASSERT_TRUE(model) << model.status().message();
  ASSERT_EQ(model->colours.size(), 4u);
  EXPECT_EQ(model->colours[1], (std::array<uint8_t, 3>{0, 255, 0}));
  ASSERT_EQ(model->triangles.size(), 2u);
  EXPECT_EQ(model->triangles[1], Eigen::Vector3i(0, 2, 3));
}

TEST(ModelFile, FringesTexturedObjTakesItsColoursFromTheTexture) {
  test::TempDir dir;
  // A 4x3 depth map (one hole) and a grey texture whose value encodes the pixel.
  Image<float> depth(4, 3);
  Image<uint8_t> texture(4, 3);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 4; ++x) {
      depth.at(x, y) = 500.0f + float(x + y);
      texture.at(x, y) = uint8_t(10 * (y * 4 + x) + 5);
    }
  depth.at(3, 2) = std::nanf("");
  ASSERT_TRUE(writePng8(dir.file("texture.png"), texture.cview(), 4, 1).isOk());
  ASSERT_TRUE(writeObjGridMesh(dir.file("mesh.obj"), depth.cview(), 100.0f, "texture.png"));
  auto model = readModel(dir.file("mesh.obj"));
  ASSERT_TRUE(model) << model.status().message();
  ASSERT_EQ(model->positions.size(), 11u);
  ASSERT_EQ(model->colours.size(), 11u);
  EXPECT_FALSE(model->triangles.empty());
  EXPECT_TRUE(model->note.empty()) << model->note;
  // Vertices are written row by row, skipping the hole: vertex k is pixel k.
  for (int k = 0; k < 11; ++k) EXPECT_EQ(model->colours[std::size_t(k)][0], 10 * k + 5) << k;

  // Without the texture the mesh still loads, uncoloured, and says why.
  std::filesystem::remove(dir.file("texture.png"));
  model = readModel(dir.file("mesh.obj"));
  ASSERT_TRUE(model) << model.status().message();
  EXPECT_TRUE(model->colours.empty());
  EXPECT_NE(model->note.find("texture.png not loaded"), std::string::npos) << model->note;
}

TEST(ModelFile, BadInputNamesTheProblem) {
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
      "property float z\n";
  std::string truncated_binary =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1000000\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n";
  truncated_binary += std::string(20, '\0');
  struct Case {
    std::string text, expected;
  } cases[] = {
      {"ply\nformat binary_middle_endian 1.0\nend_header\n", "unknown PLY format"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n",
       "without format or end_header"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n",
       "need x, y and z"},
      {"ply\nformat ascii 1.0\nelement vertex -4\nend_header\n", "bad element line"},
      {"ply\nformat ascii 1.0\nproperty float x\nend_header\n", "property before any element"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty half x\nend_header\n", "bad property"},
      {"ply\nformat ascii 1.0\nbogus\nend_header\n", "unknown header keyword"},
      {truncated_binary, "vertex 1 is truncated"},
      {header + "end_header\n0 0 1\n0 0\n", "vertex 1 is truncated"},
      {header + "end_header\n0 0 1\n0 nan 1\n", "not a finite position"},
      {header + "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 1\n1 0 "
                "1\n3 0 1 2\n",
       "refers to vertex 3 of 2"},
      {header + "element face 1\nproperty list int int vertex_indices\nend_header\n0 0 1\n1 0 "
                "1\n5000 0 1\n",
       "bad list length"},
      {header + "element face 1\nproperty list float int vertex_indices\nend_header\n",
       "bad list count type"},
      {header + "end_header\n0 0 1\n0 x 1\n", "vertex 1 is truncated or malformed"},
      {"v 0 0 1\nv 1 0 1\nf 1 2 7\n", "bad face reference '7'"},
      {"v 0 0 1\nv 1 0 1\nv 1 1 1\nf 1/4 2 3\n", "bad texture reference"},
      {"v 0 0\n", "line 1: bad vertex"},
      {"v 0 0 1\nv 1 0 1\nf 1 2\n", "fewer than 3 vertices"},
      {"v 1e39 0 1\n", "not a finite position"},
      {"vt a b\n", "bad texture coordinate"},
      {"# nothing here\n", "no vertices"},
      {"", "no vertices"},
  };
  for (const Case& c : cases) {
    auto model = parse(c.text);
    ASSERT_FALSE(model) << c.expected;
    EXPECT_EQ(model.status().code(), ErrorCode::kBadInput) << c.expected;
    EXPECT_NE(model.status().message().find(c.expected), std::string::npos)
        << "wanted '" << c.expected << "' in: " << model.status().message();
    EXPECT_NE(model.status().message().find("model.ply"), std::string::npos);
  }
  auto missing = readModel("/nonexistent/cloud.ply");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.status().code(), ErrorCode::kNotFound);
}

}  // namespace
}  // namespace fringe::io
