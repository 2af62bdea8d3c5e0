// Scene spec parsing, mesh loading and exact ray intersection.
#include "fringe/capture/scene.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>

#include "fringe/io/model_file.h"
#include "triangle_hierarchy.h"

namespace fringe::capture {
namespace {

constexpr double kDegrees = std::numbers::pi / 180.0;

std::string trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return std::string(s.substr(b, e - b + 1));
}

bool parseNumbers(const std::string& text, std::vector<double>& out) {
  out.clear();
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const std::string t = trim(item);
    if (t.empty()) return false;
    const double v = std::strtod(t.c_str(), &end);
    if (end != t.c_str() + t.size() || !std::isfinite(v)) return false;
    out.push_back(v);
  }
  return !out.empty();
}

Eigen::Matrix3d rotationFromDegrees(const Eigen::Vector3d& d) {
  return (Eigen::AngleAxisd(d.z() * kDegrees, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(d.y() * kDegrees, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(d.x() * kDegrees, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// Slab test against an axis-aligned box; returns entry distance and the entry face's axis.
bool intersectBox(const Eigen::Vector3d& o, const Eigen::Vector3d& inv_d, const Eigen::Vector3d& lo,
                  const Eigen::Vector3d& hi, double t_min, double t_max, double* t_hit, int* axis,
                  bool* inside) {
  double t0 = t_min, t1 = t_max;
  int entry_axis = -1, exit_axis = -1;
  for (int a = 0; a < 3; ++a) {
    double ta = (lo[a] - o[a]) * inv_d[a];
    double tb = (hi[a] - o[a]) * inv_d[a];
    if (ta > tb) std::swap(ta, tb);
    if (std::isnan(ta) || std::isnan(tb)) {
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    if (ta > t0) {
      t0 = ta;
      entry_axis = a;
    }
    if (tb < t1) {
      t1 = tb;
      exit_axis = a;
    }
    if (t0 > t1) return false;
  }
  if (entry_axis >= 0) {
    *t_hit = t0;
    *axis = entry_axis;
    *inside = false;
    return true;
  }
  // The origin is inside the box: the exit face is what the ray sees.
  if (exit_axis < 0) return false;
  *t_hit = t1;
  *axis = exit_axis;
  *inside = true;
  return true;
}

struct MeshHierarchy {
  TriangleMesh mesh;
  detail::TriangleHierarchy bvh;
};

}  // namespace

// One entry per spec object, null for the analytic shapes.
struct SceneMeshes {
  std::vector<std::shared_ptr<const MeshHierarchy>> objects;
};

struct Scene::Posed {
  SceneObject spec;

  // Plain or textured albedo at plane-local point p.
  double albedoAt(const Eigen::Vector3d& p) const {
    if (!spec.texture) return spec.albedo;
    const Image<uint8_t>& tex = *spec.texture;
    const double u = p.x() / spec.texel_mm + 0.5 * tex.width();
    const double v = p.y() / spec.texel_mm + 0.5 * tex.height();
    if (!(u >= 0.0 && v >= 0.0 && u < tex.width() && v < tex.height())) return spec.albedo;
    return spec.albedo * tex.at(int(u), int(v)) / 255.0;
  }
  Eigen::Matrix3d rotation;  // object -> camera
  Eigen::Vector3d position;
  std::shared_ptr<const MeshHierarchy> mesh;  // mesh and head objects: shared by every frame
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> boxes;  // box and steps, object frame

  bool intersectLocal(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min,
                      double t_max, double* t_hit, Eigen::Vector3d* n) const {
    switch (spec.kind) {
      case ShapeKind::kPlane: {
        if (std::fabs(d.z()) < 1e-15) return false;
        const double t = -o.z() / d.z();
        if (!(t > t_min && t < t_max)) return false;
        const Eigen::Vector3d p = o + t * d;
        if (std::fabs(p.x()) > 0.5 * spec.size.x() || std::fabs(p.y()) > 0.5 * spec.size.y())
          return false;
        *t_hit = t;
        *n = Eigen::Vector3d(0, 0, -1);
        return true;
      }
      case ShapeKind::kSphere: {
        const double b = o.dot(d);
        const double c = o.squaredNorm() - spec.radius * spec.radius;
        const double disc = b * b - c;
        if (disc < 0.0) return false;
        const double root = std::sqrt(disc);
        double t = -b - root;
        if (!(t > t_min)) t = -b + root;
        if (!(t > t_min && t < t_max)) return false;
        *t_hit = t;
        *n = (o + t * d) / spec.radius;
        return true;
      }
      case ShapeKind::kBox:
      case ShapeKind::kSteps: {
        const Eigen::Vector3d inv_d = d.cwiseInverse();
        bool found = false;
        double best = t_max;
        for (const auto& [lo, hi] : boxes) {
          double t;
          int axis;
          bool inside;
          if (intersectBox(o, inv_d, lo, hi, t_min, best, &t, &axis, &inside) && t > t_min &&
              t < best) {
            best = t;
            found = true;
            *n = Eigen::Vector3d::Zero();
            (*n)[axis] = 1.0;
          }
        }
        if (found) *t_hit = best;
        return found;
      }
      case ShapeKind::kMesh:
      case ShapeKind::kHead:
        return mesh->bvh.nearest(o, d, t_min, t_max, t_hit, n);
    }
    return false;
  }

  // Whether anything of the object lies on the ray with t in (t_min, t_max).
  bool anyHitLocal(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min, double t_max) const {
    if (spec.kind == ShapeKind::kMesh || spec.kind == ShapeKind::kHead) return mesh->bvh.anyHit(o, d, t_min, t_max);
    double t;
    Eigen::Vector3d n;
    return intersectLocal(o, d, t_min, t_max, &t, &n);
  }
};

Scene::Scene() = default;
Scene::~Scene() = default;

Result<std::shared_ptr<const SceneMeshes>> Scene::loadMeshes(const SceneSpec& spec) {
  auto meshes = std::make_shared<SceneMeshes>();
  meshes->objects.resize(spec.objects.size());
  for (std::size_t i = 0; i < spec.objects.size(); ++i) {
    const SceneObject& o = spec.objects[i];
    if (o.kind != ShapeKind::kMesh && o.kind != ShapeKind::kHead) continue;
    auto built = std::make_shared<MeshHierarchy>();
    if (o.kind == ShapeKind::kMesh) {
      auto mesh = readTriangleMesh(o.mesh_file);
      if (!mesh.isOk()) return mesh.status();
      built->mesh = std::move(mesh).value();
    } else {
      built->mesh = headMesh();
    }
    for (auto& v : built->mesh.vertices) v *= float(o.mesh_scale);
    built->bvh.build(built->mesh);
    meshes->objects[i] = std::move(built);
  }
  return std::shared_ptr<const SceneMeshes>(std::move(meshes));
}

Result<std::unique_ptr<Scene>> Scene::build(const SceneSpec& spec, int frame) {
  auto meshes = loadMeshes(spec);
  if (!meshes.isOk()) return meshes.status();
  return pose(spec, *meshes.value(), frame);
}

std::unique_ptr<Scene> Scene::pose(const SceneSpec& spec, const SceneMeshes& meshes, int frame) {
  std::unique_ptr<Scene> scene(new Scene());
  for (std::size_t i = 0; i < spec.objects.size(); ++i) {
    auto posed = std::make_unique<Posed>();
    posed->spec = spec.objects[i];
    const SceneObject& o = posed->spec;
    const double swing =
        std::sin(2.0 * 3.14159265358979323846 * double(frame) / double(o.sway_period));
    posed->rotation = rotationFromDegrees(o.rotation_degrees + double(frame) * o.spin_degrees +
                                          swing * o.sway_degrees);
    posed->position = o.position + double(frame) * o.velocity;
    const Eigen::Vector3d half = 0.5 * o.size;
    if (o.kind == ShapeKind::kBox) {
      posed->boxes.push_back({-half, half});
    } else if (o.kind == ShapeKind::kSteps) {
      // Terrace k spans its slice of x; all share the back face at +D/2, the first is D deep.
      for (int k = 0; k < o.step_count; ++k) {
        const double x0 = -half.x() + o.size.x() * k / o.step_count;
        const double x1 = -half.x() + o.size.x() * (k + 1) / o.step_count;
        const double depth = o.size.z() * (1.0 - double(k) / o.step_count);
        posed->boxes.push_back({Eigen::Vector3d(x0, -half.y(), half.z() - depth),
                                Eigen::Vector3d(x1, half.y(), half.z())});
      }
    } else if (o.kind == ShapeKind::kMesh || o.kind == ShapeKind::kHead) {
      posed->mesh = meshes.objects.at(i);
    }
    scene->objects_.push_back(std::move(posed));
  }
  return scene;
}

bool Scene::intersect(const Ray& ray, double t_min, double t_max, Hit* hit) const {
  bool found = false;
  double best = t_max;
  for (std::size_t i = 0; i < objects_.size(); ++i) {
    const Posed& p = *objects_[i];
    const Eigen::Vector3d o = p.rotation.transpose() * (ray.origin - p.position);
    const Eigen::Vector3d d = p.rotation.transpose() * ray.direction;
    double t;
    Eigen::Vector3d n;
    if (p.intersectLocal(o, d, t_min, best, &t, &n)) {
      best = t;
      found = true;
      hit->t = t;
      Eigen::Vector3d world_n = p.rotation * n;
      if (world_n.dot(ray.direction) > 0.0) world_n = -world_n;
      hit->normal = world_n;
      hit->albedo = p.spec.texture ? p.albedoAt(o + t * d) : p.spec.albedo;
      hit->object = int(i);
    }
  }
  return found;
}

bool Scene::occluded(const Ray& ray, double t_min, double t_max) const {
  for (const auto& posed : objects_) {
    const Posed& p = *posed;
    const Eigen::Vector3d o = p.rotation.transpose() * (ray.origin - p.position);
    const Eigen::Vector3d d = p.rotation.transpose() * ray.direction;
    if (p.anyHitLocal(o, d, t_min, t_max)) return true;
  }
  return false;
}

bool Scene::textured(int object) const {
  return object >= 0 && std::size_t(object) < objects_.size() &&
         objects_[std::size_t(object)]->spec.kind == ShapeKind::kPlane &&
         objects_[std::size_t(object)]->spec.texture != nullptr;
}

double Scene::albedoAlong(int object, const Ray& ray) const {
  const Posed& p = *objects_[std::size_t(object)];
  const Eigen::Vector3d o = p.rotation.transpose() * (ray.origin - p.position);
  const Eigen::Vector3d d = p.rotation.transpose() * ray.direction;
  if (std::fabs(d.z()) < 1e-15) return std::numeric_limits<double>::quiet_NaN();
  const Eigen::Vector3d local = o - (o.z() / d.z()) * d;
  if (std::fabs(local.x()) > 0.5 * p.spec.size.x() || std::fabs(local.y()) > 0.5 * p.spec.size.y())
    return std::numeric_limits<double>::quiet_NaN();
  return p.albedoAt(local);
}

Result<SceneSpec> parseSceneSpec(std::string_view text) {
  SceneSpec spec;
  std::string cleaned;
  // Comments run to the end of the line; lines and ';' both separate objects.
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '#') {
      while (i < text.size() && text[i] != '\n') ++i;
      cleaned += ';';
      continue;
    }
    cleaned += text[i] == '\n' ? ';' : text[i];
  }
  std::stringstream objects(cleaned);
  std::string entry;
  int index = 0;
  while (std::getline(objects, entry, ';')) {
    const std::string item = trim(entry);
    if (item.empty()) continue;
    ++index;
    std::stringstream words(item);
    std::string kind;
    words >> kind;
    SceneObject o;
    const std::string where = "scene object " + std::to_string(index) + " (" + kind + ")";
    if (kind == "plane") {
      o.kind = ShapeKind::kPlane;
    } else if (kind == "sphere") {
      o.kind = ShapeKind::kSphere;
    } else if (kind == "box") {
      o.kind = ShapeKind::kBox;
      o.size = {200, 200, 200};
    } else if (kind == "steps") {
      o.kind = ShapeKind::kSteps;
      o.size = {300, 300, 120};
    } else if (kind == "mesh") {
      o.kind = ShapeKind::kMesh;
    } else if (kind == "head") {
      o.kind = ShapeKind::kHead;
    } else {
      return badInput("scene object " + std::to_string(index) + ": unknown shape '" + kind +
                      "' (plane, sphere, box, steps, mesh, head)");
    }
    std::string pair;
    std::vector<double> v;
    while (words >> pair) {
      const auto eq = pair.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == pair.size()) {
        return badInput(where + ": '" + pair + "' is not key=value");
      }
      const std::string key = pair.substr(0, eq);
      const std::string value = pair.substr(eq + 1);
      if (key == "file") {
        if (o.kind != ShapeKind::kMesh) return badInput(where + ": file= is for meshes only");
        o.mesh_file = value;
        continue;
      }
      if (!parseNumbers(value, v))
        return badInput(where + ": " + key + "=" + value + " is not a number list");
      auto vec3 = [&](Eigen::Vector3d& out) -> Status {
        if (v.size() != 3)
          return badInput(where + ": " + key + " needs 3 numbers, got " + std::to_string(v.size()));
        out = {v[0], v[1], v[2]};
        return Status::ok();
      };
      Status s = Status::ok();
      if (key == "at") {
        s = vec3(o.position);
      } else if (key == "rot") {
        s = vec3(o.rotation_degrees);
      } else if (key == "vel") {
        s = vec3(o.velocity);
      } else if (key == "spin") {
        s = vec3(o.spin_degrees);
      } else if (key == "sway") {
        s = vec3(o.sway_degrees);
      } else if (key == "period") {
        if (v.size() != 1 || v[0] < 2 || v[0] > 1e6 || v[0] != std::floor(v[0])) {
          return badInput(where + ": period must be a whole number of frames, 2 or more");
        }
        o.sway_period = int(v[0]);
      } else if (key == "albedo") {
        if (v.size() != 1 || v[0] < 0.0 || v[0] > 1.0)
          return badInput(where + ": albedo must be one number in 0..1");
        o.albedo = v[0];
      } else if (key == "r" && o.kind == ShapeKind::kSphere) {
        if (v.size() != 1 || v[0] <= 0.0)
          return badInput(where + ": r must be one positive number (mm)");
        o.radius = v[0];
      } else if (key == "size" && o.kind != ShapeKind::kSphere && o.kind != ShapeKind::kMesh) {
        const std::size_t want = o.kind == ShapeKind::kPlane ? 2 : 3;
        if (v.size() != want)
          return badInput(where + ": size needs " + std::to_string(want) + " numbers");
        for (double x : v) {
          if (x <= 0.0) return badInput(where + ": size must be positive (mm)");
        }
        o.size = {v[0], v[1], want == 3 ? v[2] : 0.0};
      } else if (key == "count" && o.kind == ShapeKind::kSteps) {
        if (v.size() != 1 || v[0] < 1 || v[0] > 64 || v[0] != std::floor(v[0])) {
          return badInput(where + ": count must be a whole number 1..64");
        }
        o.step_count = int(v[0]);
      } else if (key == "scale" && (o.kind == ShapeKind::kMesh || o.kind == ShapeKind::kHead)) {
        if (v.size() != 1 || v[0] <= 0.0) return badInput(where + ": scale must be positive");
        o.mesh_scale = v[0];
      } else {
        return badInput(where + ": unknown key '" + key + "'");
      }
      if (!s.isOk()) return s;
    }
    if (o.kind == ShapeKind::kMesh && o.mesh_file.empty())
      return badInput(where + ": mesh needs file=PATH");
    spec.objects.push_back(o);
  }
  if (spec.objects.empty()) return badInput("scene spec has no objects");
  return spec;
}

TriangleMesh headMesh() {
  // An ellipsoid skull (radii 75, 105, 90 mm) with a nose and two eye sockets as smooth radial
  // bumps, tessellated on a latitude-longitude grid fine enough (2-3 mm) for a 1 m working
  // distance.
  TriangleMesh mesh;
  constexpr int kLat = 96, kLon = 128;
  const double pi = 3.14159265358979323846;
  const Eigen::Vector3d radii(75.0, 105.0, 90.0);
  auto bump = [](const Eigen::Vector3d& dir, const Eigen::Vector3d& centre, double width,
                 double height) {
    const double angle = std::acos(std::clamp(dir.dot(centre.normalized()), -1.0, 1.0));
    return height * std::exp(-(angle / width) * (angle / width));
  };
  const Eigen::Vector3d nose(0.0, 0.12, -1.0), left_eye(-0.38, -0.22, -1.0),
      right_eye(0.38, -0.22, -1.0);
  for (int i = 0; i <= kLat; ++i) {
    const double polar = pi * i / kLat;  // 0 at the crown (-y, up in the image)
    for (int j = 0; j < kLon; ++j) {
      const double around = 2.0 * pi * j / kLon;
      const Eigen::Vector3d dir(std::sin(polar) * std::sin(around), -std::cos(polar),
                                -std::sin(polar) * std::cos(around));
      const double scale = 1.0 + (bump(dir, nose, 0.22, 22.0) - bump(dir, left_eye, 0.16, 9.0) -
                                  bump(dir, right_eye, 0.16, 9.0)) /
                                     90.0;
      mesh.vertices.emplace_back((dir.cwiseProduct(radii) * scale).cast<float>());
    }
  }
  for (int i = 0; i < kLat; ++i) {
    for (int j = 0; j < kLon; ++j) {
      const int a = i * kLon + j, b = i * kLon + (j + 1) % kLon, c = a + kLon, d = b + kLon;
      mesh.triangles.emplace_back(a, b, d);
      mesh.triangles.emplace_back(a, d, c);
    }
  }
  return mesh;
}

SceneSpec defaultScene() {
  auto spec = parseSceneSpec(
      "plane at=0,0,1300 albedo=0.7; sphere r=150 at=-150,-20,950 albedo=0.9; "
      "steps size=300,360,150 count=3 at=220,20,1100 rot=0,-15,0 albedo=0.8");
  return std::move(spec).value();
}

namespace {
// A scene mesh is the model's surface: a point cloud cannot be ray-traced.
Result<TriangleMesh> toTriangleMesh(io::Model&& model, const std::string& path) {
  if (model.triangles.empty()) return badInput("mesh " + path + " has no triangles");
  TriangleMesh mesh;
  mesh.vertices = std::move(model.positions);
  mesh.triangles = std::move(model.triangles);
  return mesh;
}
}  // namespace

Result<TriangleMesh> readTriangleMesh(const std::string& path) {
  auto model = io::readModel(path);
  if (!model) return model.status();
  return toTriangleMesh(std::move(model.value()), path);
}

Result<TriangleMesh> parseTriangleMesh(std::istream& in, const std::string& path) {
  auto model = io::parseModel(in, path);
  if (!model) return model.status();
  return toTriangleMesh(std::move(model.value()), path);
}

}  // namespace fringe::capture
