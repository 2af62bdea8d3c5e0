// PLY point clouds and OBJ grid meshes, built in memory and written atomically.
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>

#include "fringe/io/atomic_file.h"
#include "fringe/io/writers.h"

namespace fringe::io {
namespace {

static_assert(std::endian::native == std::endian::little,
              "binary PLY is written by copying little-endian floats");

void appendFloat(std::string& s, float v, int precision) {
  char buffer[32];
  const auto r = std::to_chars(buffer, buffer + sizeof(buffer), v, std::chars_format::fixed, precision);
  s.append(buffer, r.ptr);
}

void appendInt(std::string& s, long long v) {
  char buffer[24];
  const auto r = std::to_chars(buffer, buffer + sizeof(buffer), v);
  s.append(buffer, r.ptr);
}

}  // namespace

Status writePly(const std::string& path, const decode::CloudPoint* points, std::size_t count,
                bool ascii) {
  std::string data;
  data += "ply\nformat ";
  data += ascii ? "ascii 1.0\n" : "binary_little_endian 1.0\n";
  data += "comment written by Fringe\nelement vertex " + std::to_string(count) +
          "\nproperty float x\nproperty float y\nproperty float z\n"
          "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";
  if (ascii) {
    data.reserve(data.size() + count * 40);
    for (std::size_t i = 0; i < count; ++i) {
      const decode::CloudPoint& p = points[i];
      appendFloat(data, p.x, 4);
      data += ' ';
      appendFloat(data, p.y, 4);
      data += ' ';
      appendFloat(data, p.z, 4);
      data += ' ';
      appendInt(data, p.r);
      data += ' ';
      appendInt(data, p.g);
      data += ' ';
      appendInt(data, p.b);
      data += '\n';
    }
  } else {
    const std::size_t header = data.size();
    data.resize(header + count * 15);
    char* out = data.data() + header;
    for (std::size_t i = 0; i < count; ++i, out += 15) {
      std::memcpy(out, &points[i].x, 12);  // x, y, z are adjacent floats
      out[12] = char(points[i].r);
      out[13] = char(points[i].g);
      out[14] = char(points[i].b);
    }
  }
  return writeFileAtomically(path, data);
}

Result<MeshStats> writeObjGridMesh(const std::string& path, ImageView<const float> depth,
                                   float max_depth_step, const std::string& texture_name) {
  return writeObjGridMesh(path, depth, {}, {}, max_depth_step, texture_name);
}

Result<MeshStats> writeObjGridMesh(const std::string& path, ImageView<const float> depth,
                                   ImageView<const float> x_mm, ImageView<const float> y_mm,
                                   float max_depth_step, const std::string& texture_name) {
  const bool metric = !x_mm.empty() && !y_mm.empty();
  const int width = depth.width();
  const int height = depth.height();
  Image<int32_t> vertex_of(width, height);
  MeshStats stats;
  std::string data = "# written by Fringe: grid mesh over the depth map\n";
  if (!texture_name.empty()) data += "# texture: " + texture_name + "\n";
  const float half_w = 0.5f * float(width);
  const float half_h = 0.5f * float(height);
  for (int y = 0; y < height; ++y) {
    const float* d = depth.row(y);
    int32_t* v = vertex_of.row(y);
    for (int x = 0; x < width; ++x) {
      if (!std::isfinite(d[x])) {
        v[x] = 0;
        continue;
      }
      v[x] = int32_t(++stats.vertices);  // OBJ indices start at 1
      data += "v ";
      appendFloat(data, metric ? x_mm.row(y)[x] : float(x) - half_w, metric ? 4 : 1);
      data += ' ';
      appendFloat(data, metric ? y_mm.row(y)[x] : half_h - float(y), metric ? 4 : 1);
      data += ' ';
      appendFloat(data, d[x], 4);
      data += '\n';
    }
  }
  if (!texture_name.empty()) {
    for (int y = 0; y < height; ++y) {
      const float* d = depth.row(y);
      for (int x = 0; x < width; ++x) {
        if (!std::isfinite(d[x])) continue;
        data += "vt ";
        appendFloat(data, (float(x) + 0.5f) / float(width), 6);
        data += ' ';
        appendFloat(data, 1.0f - (float(y) + 0.5f) / float(height), 6);
        data += '\n';
      }
    }
  }
  auto face = [&](int32_t a, int32_t b, int32_t c) {
    data += "f ";
    for (const int32_t i : {a, b, c}) {
      appendInt(data, i);
      if (!texture_name.empty()) {
        data += '/';
        appendInt(data, i);
      }
      data += ' ';
    }
    data.back() = '\n';
    ++stats.triangles;
  };
  auto close = [&](float a, float b) { return std::fabs(a - b) <= max_depth_step; };
  for (int y = 0; y + 1 < height; ++y) {
    const float* d0 = depth.row(y);
    const float* d1 = depth.row(y + 1);
    const int32_t* v0 = vertex_of.row(y);
    const int32_t* v1 = vertex_of.row(y + 1);
    for (int x = 0; x + 1 < width; ++x) {
      // Triangles (x,y) (x,y+1) (x+1,y) and (x+1,y) (x,y+1) (x+1,y+1), counter-clockwise
      // seen from the camera (+z towards the viewer).
      if (v0[x] && v1[x] && v0[x + 1]) {
        if (close(d0[x], d1[x]) && close(d0[x], d0[x + 1]) && close(d1[x], d0[x + 1])) {
          face(v0[x], v1[x], v0[x + 1]);
        } else {
          ++stats.dropped_triangles;
        }
      }
      if (v0[x + 1] && v1[x] && v1[x + 1]) {
        if (close(d0[x + 1], d1[x]) && close(d0[x + 1], d1[x + 1]) && close(d1[x], d1[x + 1])) {
          face(v0[x + 1], v1[x], v1[x + 1]);
        } else {
          ++stats.dropped_triangles;
        }
      }
    }
  }
  FRINGE_RETURN_IF_ERROR(writeFileAtomically(path, data));
  return stats;
}

}  // namespace fringe::io
