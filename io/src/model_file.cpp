#include "fringe/io/model_file.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "fringe/io/image_io.h"

namespace fringe::io {
namespace {

constexpr long kMaxElementCount = 1L << 28;  // far above any scan; bounds loop counters
constexpr int kMaxPolygon = 1000;

std::string trimmed(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

// The PLY scalar types, by their two spellings.
enum class PlyType { kInvalid, kI8, kU8, kI16, kU16, kI32, kU32, kF32, kF64 };
PlyType plyType(const std::string& t) {
  if (t == "char" || t == "int8") return PlyType::kI8;
  if (t == "uchar" || t == "uint8") return PlyType::kU8;
  if (t == "short" || t == "int16") return PlyType::kI16;
  if (t == "ushort" || t == "uint16") return PlyType::kU16;
  if (t == "int" || t == "int32") return PlyType::kI32;
  if (t == "uint" || t == "uint32") return PlyType::kU32;
  if (t == "float" || t == "float32") return PlyType::kF32;
  if (t == "double" || t == "float64") return PlyType::kF64;
  return PlyType::kInvalid;
}
int plySize(PlyType t) {
  switch (t) {
    case PlyType::kI8:
    case PlyType::kU8:
      return 1;
    case PlyType::kI16:
    case PlyType::kU16:
      return 2;
    case PlyType::kI32:
    case PlyType::kU32:
    case PlyType::kF32:
      return 4;
    case PlyType::kF64:
      return 8;
    case PlyType::kInvalid:
      break;
  }
  return 0;
}
bool isFloat(PlyType t) {
  return t == PlyType::kF32 || t == PlyType::kF64;
}

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kInvalid;
  bool list = false;
  PlyType count_type = PlyType::kInvalid;
};
struct PlyElement {
  std::string name;
  long count = 0;
  std::vector<PlyProperty> properties;
};

enum class PlyFormat { kAscii, kLittleEndian, kBigEndian };

// Reads one scalar of the file's format; false at the end of the data or on a bad token.
class PlyValues {
 public:
  PlyValues(std::istream& in, PlyFormat format) : in_(in), format_(format) {}
  bool read(PlyType type, double* out) {
    if (format_ == PlyFormat::kAscii) {
      std::string token;
      if (!(in_ >> token)) return false;
      char* end = nullptr;
      errno = 0;
      *out = std::strtod(token.c_str(), &end);
      return end != token.c_str() && *end == '\0' && errno == 0;
    }
    unsigned char b[8];
    const int size = plySize(type);
    if (size == 0 || !in_.read(reinterpret_cast<char*>(b), size)) return false;
    const bool little_host = [] {
      const uint16_t one = 1;
      unsigned char c = 0;
      std::memcpy(&c, &one, 1);
      return c == 1;
    }();
    if ((format_ == PlyFormat::kLittleEndian) != little_host) std::reverse(b, b + size);
    switch (type) {
      case PlyType::kI8:
        *out = double(int8_t(b[0]));
        break;
      case PlyType::kU8:
        *out = double(b[0]);
        break;
      case PlyType::kI16: {
        int16_t v;
        std::memcpy(&v, b, 2);
        *out = v;
        break;
      }
      case PlyType::kU16: {
        uint16_t v;
        std::memcpy(&v, b, 2);
        *out = v;
        break;
      }
      case PlyType::kI32: {
        int32_t v;
        std::memcpy(&v, b, 4);
        *out = v;
        break;
      }
      case PlyType::kU32: {
        uint32_t v;
        std::memcpy(&v, b, 4);
        *out = v;
        break;
      }
      case PlyType::kF32: {
        float v;
        std::memcpy(&v, b, 4);
        *out = double(v);
        break;
      }
      case PlyType::kF64: {
        std::memcpy(out, b, 8);
        break;
      }
      case PlyType::kInvalid:
        return false;
    }
    return true;
  }

 private:
  std::istream& in_;
  PlyFormat format_;
};

bool finitePosition(double x, double y, double z, Eigen::Vector3f* out) {
  if (!(std::fabs(x) < 1e30 && std::fabs(y) < 1e30 && std::fabs(z) < 1e30)) return false;
  *out = Eigen::Vector3f(float(x), float(y), float(z));
  return true;
}

uint8_t colourByte(double v, bool unit_range) {
  if (!std::isfinite(v)) return 0;
  const double scaled = unit_range ? v * 255.0 : v;
  return uint8_t(std::lround(std::clamp(scaled, 0.0, 255.0)));
}

// Fans a polygon into triangles after checking its indices (0-based) against the vertices.
Status addPolygon(const std::vector<long>& polygon, std::size_t vertex_count,
                  const std::string& where, Model& model) {
  if (polygon.size() < 3) return badInput(where + " has fewer than 3 vertices");
  for (long v : polygon) {
    if (v < 0 || std::size_t(v) >= vertex_count)
      return badInput(where + " refers to vertex " + std::to_string(v + 1) + " of " +
                      std::to_string(vertex_count));
  }
  for (std::size_t k = 1; k + 1 < polygon.size(); ++k)
    model.triangles.emplace_back(int(polygon[0]), int(polygon[k]), int(polygon[k + 1]));
  return Status::ok();
}

Result<Model> parsePly(std::istream& in, const std::string& name) {
  std::vector<PlyElement> elements;
  PlyFormat format = PlyFormat::kAscii;
  bool have_format = false, have_end = false;
  std::string line;
  int line_number = 1;
  while (std::getline(in, line)) {
    ++line_number;
    const std::string where = name + ": header line " + std::to_string(line_number);
    std::istringstream ls(trimmed(line));
    std::string word;
    ls >> word;
    if (word == "format") {
      std::string f;
      ls >> f;
      if (f == "ascii")
        format = PlyFormat::kAscii;
      else if (f == "binary_little_endian")
        format = PlyFormat::kLittleEndian;
      else if (f == "binary_big_endian")
        format = PlyFormat::kBigEndian;
      else
        return badInput(where + ": unknown PLY format '" + f + "'");
      have_format = true;
    } else if (word == "element") {
      PlyElement e;
      if (!(ls >> e.name >> e.count) || e.count < 0 || e.count > kMaxElementCount)
        return badInput(where + ": bad element line");
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty()) return badInput(where + ": property before any element");
      PlyProperty p;
      std::string type;
      ls >> type;
      if (type == "list") {
        std::string count_type, item_type;
        ls >> count_type >> item_type >> p.name;
        p.list = true;
        p.count_type = plyType(count_type);
        p.type = plyType(item_type);
        if (p.count_type == PlyType::kInvalid || isFloat(p.count_type))
          return badInput(where + ": bad list count type '" + count_type + "'");
      } else {
        ls >> p.name;
        p.type = plyType(type);
      }
      if (p.type == PlyType::kInvalid || p.name.empty())
        return badInput(where + ": bad property '" + trimmed(line) + "'");
      elements.back().properties.push_back(p);
    } else if (word == "end_header") {
      have_end = true;
      break;
    } else if (word != "comment" && word != "obj_info" && !word.empty()) {
      return badInput(where + ": unknown header keyword '" + word + "'");
    }
  }
  if (!have_format || !have_end)
    return badInput(name + ": PLY header without format or end_header");

  Model model;
  PlyValues values(in, format);
  std::size_t vertex_count = 0;
  bool vertex_seen = false;
  for (const PlyElement& e : elements) {
    const bool vertex = e.name == "vertex", face = e.name == "face";
    int xi = -1, yi = -1, zi = -1, ri = -1, gi = -1, bi = -1, fi = -1;
    for (std::size_t k = 0; k < e.properties.size(); ++k) {
      const std::string& n = e.properties[k].name;
      const bool list = e.properties[k].list;
      const int i = int(k);
      if (vertex && !list) {
        if (n == "x")
          xi = i;
        else if (n == "y")
          yi = i;
        else if (n == "z")
          zi = i;
        else if (n == "red" || n == "r")
          ri = i;
        else if (n == "green" || n == "g")
          gi = i;
        else if (n == "blue" || n == "b")
          bi = i;
      }
      if (face && list && (n == "vertex_indices" || n == "vertex_index")) fi = i;
    }
    if (vertex) {
      if (xi < 0 || yi < 0 || zi < 0) return badInput(name + ": PLY vertices need x, y and z");
      vertex_seen = true;
    }
    if (face && !vertex_seen && e.count > 0)
      return badInput(name + ": PLY faces come before the vertices");
    const bool colour = vertex && ri >= 0 && gi >= 0 && bi >= 0;
    // Vectors grow as data arrives: a header's count is not trusted for an allocation.
    std::vector<double> item(e.properties.size());
    std::vector<long> polygon;
    // An element without properties holds no data, however many it claims: nothing to read.
    if (e.properties.empty()) continue;
    for (long n = 0; n < e.count; ++n) {
      // Built only when there is an error to report (it names the item).
      auto where = [&] { return name + ": " + e.name + " " + std::to_string(n); };
      for (std::size_t k = 0; k < e.properties.size(); ++k) {
        const PlyProperty& p = e.properties[k];
        if (!p.list) {
          if (!values.read(p.type, &item[k])) return badInput(where() + " is truncated or malformed");
          continue;
        }
        double count = 0;
        if (!values.read(p.count_type, &count) || !(count >= 0 && count <= kMaxPolygon))
          return badInput(where() + ": bad list length");
        if (int(k) == fi) polygon.clear();
        for (int j = 0; j < int(count); ++j) {
          double v = 0;
          if (!values.read(p.type, &v)) return badInput(where() + " is truncated or malformed");
          if (int(k) == fi) {
            if (!(v >= 0 && v < 2147483647.0))
              return badInput(where() + " has an invalid vertex index");
            polygon.push_back(long(v));
          }
        }
      }
      if (vertex) {
        Eigen::Vector3f position;
        if (!finitePosition(item[std::size_t(xi)], item[std::size_t(yi)], item[std::size_t(zi)],
                            &position))
          return badInput(where() + " is not a finite position");
        model.positions.push_back(position);
        if (colour) {
          const auto& props = e.properties;
          model.colours.push_back(
              {colourByte(item[std::size_t(ri)], isFloat(props[std::size_t(ri)].type)),
               colourByte(item[std::size_t(gi)], isFloat(props[std::size_t(gi)].type)),
               colourByte(item[std::size_t(bi)], isFloat(props[std::size_t(bi)].type))});
        }
      } else if (face && fi >= 0) {
        if (Status s = addPolygon(polygon, vertex_count, where(), model); !s.isOk()) return s;
      }
    }
    if (vertex) vertex_count = model.positions.size();
  }
  if (!vertex_seen) return badInput(name + ": PLY file has no vertex element");
  return model;
}

// OBJ: the subset scanners and mesh tools write. Texture colours are sampled at each vertex's
// first texture coordinate.
Result<Model> parseObj(std::istream& in, const std::string& name, const std::string& texture_dir) {
  Model model;
  std::vector<Eigen::Vector2f> uvs;
  std::vector<long> uv_of;  // per vertex: index into uvs, or -1
  std::string texture_name, mtllib;
  bool any_colour = false;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const std::string where = name + ": line " + std::to_string(line_number);
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "v") {
      double x = 0, y = 0, z = 0;
      if (!(ls >> x >> y >> z)) return badInput(where + ": bad vertex");
      Eigen::Vector3f position;
      if (!finitePosition(x, y, z, &position))
        return badInput(where + ": vertex is not a finite position");
      double r = 0, g = 0, b = 0;
      std::array<uint8_t, 3> c{0, 0, 0};
      if (ls >> r >> g >> b) {
        c = {colourByte(r, true), colourByte(g, true), colourByte(b, true)};
        any_colour = true;
      }
      model.positions.push_back(position);
      model.colours.push_back(c);
      uv_of.push_back(-1);
    } else if (word == "vt") {
      double u = 0, v = 0;
      if (!(ls >> u >> v) || !std::isfinite(u) || !std::isfinite(v))
        return badInput(where + ": bad texture coordinate");
      uvs.emplace_back(float(u), float(v));
    } else if (word == "f") {
      std::vector<long> polygon;
      std::string ref;
      while (ls >> ref) {
        auto index = [&](const std::string& text, long count, long* out) {
          char* end = nullptr;
          errno = 0;
          const long parsed = std::strtol(text.c_str(), &end, 10);
          if (end == text.c_str() || *end != '\0' || errno != 0 || parsed == 0 || parsed < -count ||
              parsed > count)
            return false;
          *out = parsed > 0 ? parsed - 1 : count + parsed;
          return true;
        };
        const auto slash = ref.find('/');
        long v = 0;
        if (!index(ref.substr(0, slash), long(model.positions.size()), &v))
          return badInput(where + ": bad face reference '" + ref + "'");
        if (slash != std::string::npos) {
          const auto second = ref.find('/', slash + 1);
          const std::string vt = ref.substr(
              slash + 1, second == std::string::npos ? std::string::npos : second - slash - 1);
          long t = 0;
          if (!vt.empty()) {
            if (!index(vt, long(uvs.size()), &t))
              return badInput(where + ": bad texture reference '" + ref + "'");
            if (uv_of[std::size_t(v)] < 0) uv_of[std::size_t(v)] = t;
          }
        }
        if (polygon.size() >= std::size_t(kMaxPolygon))
          return badInput(where + ": polygon too large");
        polygon.push_back(v);
      }
      if (Status s = addPolygon(polygon, model.positions.size(), where, model); !s.isOk()) return s;
    } else if (word == "mtllib") {
      std::getline(ls >> std::ws, mtllib);
      mtllib = trimmed(mtllib);
    } else if (word == "#") {
      std::string key;
      if (ls >> key && key == "texture:") {
        std::getline(ls >> std::ws, texture_name);
        texture_name = trimmed(texture_name);
      }
    }
  }
  if (model.positions.empty()) return badInput(name + ": no vertices");

  if (!texture_dir.empty() && !mtllib.empty()) {
    std::ifstream mtl(std::filesystem::path(texture_dir) / mtllib);
    std::string l;
    while (mtl && std::getline(mtl, l)) {
      std::istringstream ls(l);
      std::string w;
      if (ls >> w && w == "map_Kd") {
        std::getline(ls >> std::ws, texture_name);
        texture_name = trimmed(texture_name);
        break;
      }
    }
  }
  const bool any_uv = std::any_of(uv_of.begin(), uv_of.end(), [](long t) { return t >= 0; });
  if (!texture_dir.empty() && !texture_name.empty() && any_uv) {
    auto texture = loadImage((std::filesystem::path(texture_dir) / texture_name).string());
    if (!texture) {
      model.note = "texture " + texture_name + " not loaded (" + texture.status().message() + ")";
    } else {
      const LoadedImage& t = *texture;
      for (std::size_t i = 0; i < model.positions.size(); ++i) {
        if (uv_of[i] < 0) continue;
        const Eigen::Vector2f uv = uvs[std::size_t(uv_of[i])];
        const int x = std::clamp(int(std::floor(uv.x() * float(t.width))), 0, t.width - 1);
        const int y =
            std::clamp(int(std::floor((1.0f - uv.y()) * float(t.height))), 0, t.height - 1);
        if (t.colour) {
          const uint8_t* p = &t.rgb.at(3 * x, y);
          model.colours[i] = {p[0], p[1], p[2]};
        } else {
          const uint8_t g = t.bit_depth == 8 ? t.luma8.at(x, y) : uint8_t(t.luma16.at(x, y) >> 8);
          model.colours[i] = {g, g, g};
        }
      }
      any_colour = true;
    }
  }
  if (!any_colour) model.colours.clear();
  return model;
}

}  // namespace

Result<Model> parseModel(std::istream& in, const std::string& name,
                         const std::string& texture_dir) {
  std::string first;
  std::getline(in, first);
  if (trimmed(first) == "ply") return parsePly(in, name);
  in.clear();
  in.seekg(0);
  return parseObj(in, name, texture_dir);
}

Result<Model> readModel(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return notFound("cannot open " + path + ": " + std::strerror(errno));
  const std::string dir = std::filesystem::path(path).parent_path().string();
  return parseModel(in, path, dir.empty() ? "." : dir);
}

}  // namespace fringe::io
