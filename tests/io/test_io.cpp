// Writers read back with independent readers: a PLY parser written here, OpenEXR's own API,
// libpng for the 16-bit depth PNG and its text chunks; OBJ meshes break at discontinuities;
// writes are atomic and fail cleanly.
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <gtest/gtest.h>
#include <png.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "fringe/io/atomic_file.h"
#include "fringe/io/image_io.h"
#include "fringe/io/writers.h"
#include "test_support.h"

namespace fringe::io {
namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<decode::CloudPoint> samplePoints() {
  std::vector<decode::CloudPoint> points;
  for (int i = 0; i < 1000; ++i) {
    points.push_back({float(i) * 0.5f - 3.0f, -float(i) * 0.25f, float(std::sin(i)) * 100.0f,
                      uint8_t(i % 256), uint8_t((i * 7) % 256), uint8_t(255 - i % 256), 0});
  }
  return points;
}

// A minimal PLY reader for exactly the layout Fringe promises.
std::vector<decode::CloudPoint> parsePly(const std::string& data, bool* ascii) {
  const auto end = data.find("end_header\n");
  EXPECT_NE(end, std::string::npos);
  std::istringstream header(data.substr(0, end));
  std::string line;
  std::size_t count = 0;
  std::vector<std::string> properties;
  while (std::getline(header, line)) {
    std::istringstream words(line);
    std::string w;
    words >> w;
    if (w == "format") {
      std::string f;
      words >> f;
      *ascii = f == "ascii";
      EXPECT_TRUE(f == "ascii" || f == "binary_little_endian") << f;
    } else if (w == "element") {
      std::string name;
      words >> name >> count;
      EXPECT_EQ(name, "vertex");
    } else if (w == "property") {
      std::string type, name;
      words >> type >> name;
      properties.push_back(type + " " + name);
    }
  }
  EXPECT_EQ(properties, (std::vector<std::string>{"float x", "float y", "float z", "uchar red",
                                                  "uchar green", "uchar blue"}));
  std::vector<decode::CloudPoint> points(count);
  const char* body = data.data() + end + std::strlen("end_header\n");
  if (*ascii) {
    std::istringstream in(std::string(body, data.data() + data.size()));
    for (auto& p : points) {
      int r, g, b;
      in >> p.x >> p.y >> p.z >> r >> g >> b;
      p.r = uint8_t(r), p.g = uint8_t(g), p.b = uint8_t(b);
    }
  } else {
    EXPECT_EQ(std::size_t(data.data() + data.size() - body), count * 15);
    for (auto& p : points) {
      std::memcpy(&p.x, body, 4);
      std::memcpy(&p.y, body + 4, 4);
      std::memcpy(&p.z, body + 8, 4);
      p.r = uint8_t(body[12]), p.g = uint8_t(body[13]), p.b = uint8_t(body[14]);
      body += 15;
    }
  }
  return points;
}

TEST(ImageFileName, TakesTheReadableExtensionsInAnyCase) {
  for (const char* name : {"a.png", "b.JPG", "c.jpeg", "d.Tif", "e.tiff", "f.bmp", "g.PGM"})
    EXPECT_TRUE(io::isImageFileName(name)) << name;
  for (const char* name : {"session.json", "png", "a.png.txt", "a.exr", "noext", ".png.bak"})
    EXPECT_FALSE(io::isImageFileName(name)) << name;
}

TEST(Ply, BinaryAndAsciiRoundTrip) {
  test::TempDir dir;
  const auto points = samplePoints();
  for (const bool ascii : {false, true}) {
    const std::string path = dir.file(ascii ? "a.ply" : "b.ply");
    ASSERT_TRUE(writePly(path, points.data(), points.size(), ascii).isOk());
    bool read_ascii = !ascii;
    const auto back = parsePly(slurp(path), &read_ascii);
    EXPECT_EQ(read_ascii, ascii);
    ASSERT_EQ(back.size(), points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      const float tolerance = ascii ? 1e-4f : 0.0f;
      ASSERT_NEAR(back[i].x, points[i].x, tolerance);
      ASSERT_NEAR(back[i].z, points[i].z, ascii ? 1e-4f : 0.0f);
      ASSERT_EQ(back[i].g, points[i].g);
    }
  }
}

TEST(Exr, ChannelsRoundTripThroughOpenExrItself) {
  test::TempDir dir;
  Image<float> z(37, 21), c(37, 21);
  for (int y = 0; y < 21; ++y)
    for (int x = 0; x < 37; ++x) {
      z.at(x, y) = (x + y) % 5 == 0 ? std::nanf("") : float(x * 0.5 - y);
      c.at(x, y) = float(x) / 37.0f;
    }
  const std::string path = dir.file("d.exr");
  ASSERT_TRUE(writeExr(path, {{"Z", z.cview()}, {"confidence", c.cview()}}).isOk());

  Imf::InputFile file(path.c_str());
  const auto window = file.header().dataWindow();
  ASSERT_EQ(window.max.x - window.min.x + 1, 37);
  ASSERT_EQ(window.max.y - window.min.y + 1, 21);
  ASSERT_NE(file.header().channels().findChannel("Z"), nullptr);
  EXPECT_EQ(file.header().channels().findChannel("Z")->type, Imf::FLOAT);
  std::vector<float> back(37 * 21);
  Imf::FrameBuffer fb;
  fb.insert("Z", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(back.data()), sizeof(float),
                            37 * sizeof(float)));
  file.setFrameBuffer(fb);
  file.readPixels(window.min.y, window.max.y);
  for (int i = 0; i < 37 * 21; ++i) {
    if (std::isnan(z.data()[i])) {
      ASSERT_TRUE(std::isnan(back[std::size_t(i)]));
    } else {
      ASSERT_EQ(back[std::size_t(i)], z.data()[i]);
    }
  }
  auto ours = readExr(path);
  ASSERT_TRUE(ours);
  EXPECT_EQ(ours->channels.size(), 2u);
}

TEST(DepthPng, SixteenBitCodesAndTheEncodingInTextChunks) {
  test::TempDir dir;
  Image<float> depth(20, 10);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 20; ++x)
      depth.at(x, y) = x == 0 ? std::nanf("") : float(-50.0 + x * 3.0 + y);
  const std::string path = dir.file("depth.png");
  auto enc = writeDepthPng16(path, depth.cview(), "mm");
  ASSERT_TRUE(enc);

  FILE* f = std::fopen(path.c_str(), "rb");
  ASSERT_NE(f, nullptr);
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  png_init_io(png, f);
  png_read_png(png, info, PNG_TRANSFORM_IDENTITY, nullptr);
  EXPECT_EQ(png_get_bit_depth(png, info), 16);
  EXPECT_EQ(png_get_color_type(png, info), PNG_COLOR_TYPE_GRAY);
  png_textp text = nullptr;
  int n = 0;
  png_get_text(png, info, &text, &n);
  std::map<std::string, std::string> chunks;
  for (int i = 0; i < n; ++i) chunks[text[i].key] = text[i].text;
  ASSERT_TRUE(chunks.count("fringe:depth_offset"));
  const double offset = std::stod(chunks["fringe:depth_offset"]);
  const double scale = std::stod(chunks["fringe:depth_scale"]);
  EXPECT_EQ(chunks["fringe:depth_unit"], "mm");
  png_bytepp rows = png_get_rows(png, info);
  for (int y = 0; y < 10; ++y) {
    for (int x = 0; x < 20; ++x) {
      const int code = (rows[y][2 * x] << 8) | rows[y][2 * x + 1];
      if (x == 0) {
        EXPECT_EQ(code, 0);
      } else {
        ASSERT_GE(code, 1);
        EXPECT_NEAR(offset + (code - 1) / scale, depth.at(x, y), 1.0 / scale);
      }
    }
  }
  png_destroy_read_struct(&png, &info, nullptr);
  std::fclose(f);
  EXPECT_DOUBLE_EQ(enc->offset, offset);
}

TEST(ObjMesh, DropsTrianglesAcrossDepthSteps) {
  test::TempDir dir;
  Image<float> depth(6, 4);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 6; ++x) depth.at(x, y) = x < 3 ? 0.0f : 100.0f;  // a step between x=2 and 3
  auto stats = writeObjGridMesh(dir.file("m.obj"), depth.cview(), 10.0f);
  ASSERT_TRUE(stats);
  EXPECT_EQ(stats->vertices, 24u);
  // 5x3 cells; the 3 cells spanning the step lose both triangles.
  EXPECT_EQ(stats->triangles, 2u * 12u);
  EXPECT_EQ(stats->dropped_triangles, 6u);
  const std::string obj = slurp(dir.file("m.obj"));
  std::size_t faces = 0, vertices = 0;
  std::istringstream in(obj);
  std::string line;
  while (std::getline(in, line)) {
    faces += line.rfind("f ", 0) == 0;
    vertices += line.rfind("v ", 0) == 0;
  }
  EXPECT_EQ(faces, 24u);
  EXPECT_EQ(vertices, 24u);
}

TEST(AtomicOutput, LeavesNoTemporaryFilesAndReplacesWhole) {
  test::TempDir dir;
  const std::string path = dir.file("r.json");
  ASSERT_TRUE(writeFileAtomically(path, "first").isOk());
  ASSERT_TRUE(writeFileAtomically(path, "second").isOk());
  EXPECT_EQ(slurp(path), "second");
  std::size_t entries = 0;
  for (auto& e : std::filesystem::directory_iterator(dir.path())) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1u);
  {
    AtomicOutput abandoned(dir.file("never.bin"));
    std::ofstream(abandoned.tempPath()) << "partial";
  }  // destroyed uncommitted: its temporary file goes
  EXPECT_FALSE(std::filesystem::exists(dir.file("never.bin")));
  entries = 0;
  for (auto& e : std::filesystem::directory_iterator(dir.path())) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1u);
}

TEST(AtomicOutput, UnwritableFolderIsAnIoError) {
  test::TempDir dir;
  std::ofstream(dir.file("plain-file")) << "x";
  const Status s = prepareOutputDirectory(dir.file("plain-file") + "/out");
  EXPECT_EQ(s.code(), ErrorCode::kIo);
  EXPECT_NE(s.message().find("plain-file"), std::string::npos) << s.message();
  const Status w = writeFileAtomically(dir.file("plain-file") + "/x.json", "{}");
  EXPECT_EQ(w.code(), ErrorCode::kIo);
}

TEST(ImageIo, LoadsColourAndSixteenBitAndRejectsJunk) {
  test::TempDir dir;
  Image<uint8_t> rgb(3 * 4, 2);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 12; ++x) rgb.at(x, y) = uint8_t(x * 20);
  ASSERT_TRUE(writePng8(dir.file("c.png"), rgb.cview(), 4, 3).isOk());
  auto colour = loadImage(dir.file("c.png"));
  ASSERT_TRUE(colour) << colour.status().message();
  EXPECT_TRUE(colour->colour);
  EXPECT_EQ(colour->width, 4);
  EXPECT_EQ(colour->rgb.at(3, 0), 60);  // R of pixel 1 survives the BGR round trip

  Image<uint16_t> deep(5, 3);
  deep.fill(40000);
  ASSERT_TRUE(writePng16(dir.file("d.png"), deep.cview()).isOk());
  auto sixteen = loadImage(dir.file("d.png"));
  ASSERT_TRUE(sixteen);
  EXPECT_EQ(sixteen->bit_depth, 16);
  EXPECT_EQ(sixteen->luma16.at(2, 1), 40000);

  std::ofstream(dir.file("junk.png")) << "this is not a png";
  auto junk = loadImage(dir.file("junk.png"));
  ASSERT_FALSE(junk);
  EXPECT_EQ(junk.status().code(), ErrorCode::kBadInput);
  auto missing = loadImage(dir.file("missing.png"));
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.status().code(), ErrorCode::kNotFound);
}

}  // namespace
}  // namespace fringe::io
