// Scenes for the virtual rig: objects in the camera frame (millimetres), each with a pose, an
// albedo and an optional motion, intersected by rays exactly (analytic shapes) or through a
// bounding-volume hierarchy (triangle meshes).
//
// Scene spec, one object per ';' or line, '#' starts a comment:
//   plane  [size=W,H]                 a W x H rectangle facing the camera (default 4000 x 4000)
//   sphere r=R
//   box    size=W,H,D                 an axis-aligned box, its front face towards the camera
//   steps  size=W,H,D [count=N]       N terraces along x, the first D deep, each next one
//                                     D/N shallower, so the relief steps towards the camera
//   mesh   file=PATH [scale=S]        an OBJ or PLY (ASCII or binary) triangle mesh
//   head   [scale=S]                  a built-in head-sized mesh (150 x 210 x 180 mm, nose and
//                                     eye sockets), facing the camera
// and on every object: at=X,Y,Z (centre, mm, default 0,0,1000), rot=RX,RY,RZ (degrees, applied
// X then Y then Z), albedo=A (0..1, default 0.8), vel=VX,VY,VZ (mm per frame), spin=WX,WY,WZ
// (degrees per frame about the centre), sway=AX,AY,AZ with period=N (a rotation swinging by
// A sin(2 pi frame / N) degrees: turning, nodding; the motion repeats every N frames). Example:
//   plane at=0,0,1300; sphere r=150 at=-120,0,950; steps size=300,300,120 at=220,60,1050
// A plane may also carry a printed texture (SceneObject::texture, set in code: a calibration
// board): reflectance = albedo * texel / 255, the image centred on the plane, row 0 at -y.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <istream>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "fringe/core/image.h"
#include "fringe/core/result.h"

namespace fringe::capture {

struct Ray {
  Eigen::Vector3d origin;
  Eigen::Vector3d direction;  // unit length
};

struct Hit {
  double t = 0.0;          // distance along the ray, mm
  Eigen::Vector3d normal;  // unit, facing the ray origin
  double albedo = 0.0;
  int object = -1;
};

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;
};
// Reads OBJ (v/f lines, polygons fanned) or PLY (ascii, binary_little_endian; vertex x y z and
// face vertex_indices). Errors name the file and the line or element.
Result<TriangleMesh> readTriangleMesh(const std::string& path);
// The same from a stream; `name` is what the errors call it.
Result<TriangleMesh> parseTriangleMesh(std::istream& in, const std::string& name);

enum class ShapeKind { kPlane, kSphere, kBox, kSteps, kMesh, kHead };

struct SceneObject {
  ShapeKind kind = ShapeKind::kPlane;
  Eigen::Vector3d size{4000.0, 4000.0, 0.0};  // plane W,H; box/steps W,H,D
  double radius = 100.0;                      // sphere
  int step_count = 3;                         // steps
  std::string mesh_file;                      // mesh
  double mesh_scale = 1.0;
  Eigen::Vector3d position{0.0, 0.0, 1000.0};  // centre in the camera frame, mm
  Eigen::Vector3d rotation_degrees{0.0, 0.0, 0.0};
  double albedo = 0.8;
  Eigen::Vector3d velocity{0.0, 0.0, 0.0};      // mm per frame
  Eigen::Vector3d spin_degrees{0.0, 0.0, 0.0};  // degrees per frame
  Eigen::Vector3d sway_degrees{0.0, 0.0, 0.0};  // amplitude of the swinging rotation
  int sway_period = 60;                         // frames per swing
  // Planes: a printed texture (shared, immutable), texel_mm millimetres per texel. Texels
  // outside the plane are cut off; plane outside the texture has the plain albedo.
  std::shared_ptr<const Image<uint8_t>> texture;
  double texel_mm = 1.0;
};

// The built-in head (ShapeKind::kHead) as a triangle mesh, centred at the origin, nose -z.
TriangleMesh headMesh();

struct SceneSpec {
  std::vector<SceneObject> objects;
};
// Parses the spec above; errors say which object and which key is wrong.
Result<SceneSpec> parseSceneSpec(std::string_view text);
// The built-in scene: a wall at 1.3 m, a sphere, a set of steps, all between 0.5 and 1.5 m.
SceneSpec defaultScene();

// What of a spec does not move from frame to frame: its meshes read and scaled, their
// hierarchies built. Immutable, so shared by every Scene posed from it, from any thread.
struct SceneMeshes;

// A scene posed at one frame time, ready for ray queries. Immutable after construction, so
// one Scene may be queried from several threads.
class Scene {
 public:
  // Reads the spec's mesh files and builds their hierarchies (the slow part of a scene: a
  // moving scene loads them once and poses them per frame).
  static Result<std::shared_ptr<const SceneMeshes>> loadMeshes(const SceneSpec& spec);
  // Poses every object of `spec` at `frame` (motion applied `frame` times); `meshes` must come
  // from loadMeshes(spec), and the scene keeps a share of what it uses.
  static std::unique_ptr<Scene> pose(const SceneSpec& spec, const SceneMeshes& meshes, int frame);
  // loadMeshes + pose.
  static Result<std::unique_ptr<Scene>> build(const SceneSpec& spec, int frame);
  ~Scene();

  // Nearest hit with t in (t_min, t_max), or false.
  bool intersect(const Ray& ray, double t_min, double t_max, Hit* hit) const;
  // Whether anything lies on the ray with t in (t_min, t_max) (a shadow ray: any hit will do).
  bool occluded(const Ray& ray, double t_min, double t_max) const;

  // Whether object `object` is a plane with a texture.
  bool textured(int object) const;
  // Albedo where `ray` meets the (unbounded) plane of textured object `object`: what a
  // supersampled pixel footprint averages. NaN when the ray runs parallel to it or misses
  // the plane's rectangle.
  double albedoAlong(int object, const Ray& ray) const;

 private:
  struct Posed;
  Scene();
  std::vector<std::unique_ptr<Posed>> objects_;
};

}  // namespace fringe::capture
