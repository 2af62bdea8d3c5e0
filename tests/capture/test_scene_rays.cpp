// Ray queries of a posed scene against brute force: the triangle hierarchy's nearest hit (camera
// rays) and any hit (shadow rays) over the built-in head, posed, with every triangle tested.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <numbers>
#include <random>

#include "fringe/capture/scene.h"

namespace fringe {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

// Nearest t in (t_min, t_max) over every triangle of `mesh`, rotated by `rotation` and placed
// at `position` (what the scene does to the head), or none.
std::optional<double> bruteForceNearest(const capture::TriangleMesh& mesh, const Eigen::Matrix3d& rotation,
                                        const Eigen::Vector3d& position, const Eigen::Vector3d& origin,
                                        const Eigen::Vector3d& direction, double t_min, double t_max) {
  const Eigen::Vector3d o = rotation.transpose() * (origin - position);
  const Eigen::Vector3d d = rotation.transpose() * direction;
  std::optional<double> best;
  for (const auto& tri : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[std::size_t(tri[0])].cast<double>();
    const Eigen::Vector3d e1 = mesh.vertices[std::size_t(tri[1])].cast<double>() - a;
    const Eigen::Vector3d e2 = mesh.vertices[std::size_t(tri[2])].cast<double>() - a;
    const Eigen::Vector3d p = d.cross(e2);
    const double det = e1.dot(p);
    if (std::fabs(det) < 1e-14) continue;
    const double inv = 1.0 / det;
    const Eigen::Vector3d s = o - a;
    const double u = s.dot(p) * inv;
    if (u < 0.0 || u > 1.0) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = d.dot(q) * inv;
    if (v < 0.0 || u + v > 1.0) continue;
    const double t = e2.dot(q) * inv;
    if (t > t_min && t < t_max && (!best || t < *best)) best = t;
  }
  return best;
}

TEST(SceneRays, HeadHitsAndShadowsMatchEveryTriangleTested) {
  auto spec = capture::parseSceneSpec("head at=20,-10,800 rot=10,35,-5");
  ASSERT_TRUE(spec.isOk()) << spec.status().message();
  auto scene = capture::Scene::build(*spec, 0);
  ASSERT_TRUE(scene.isOk()) << scene.status().message();
  const capture::TriangleMesh mesh = capture::headMesh();
  ASSERT_GT(mesh.triangles.size(), 100u);
  const Eigen::Matrix3d rotation = (Eigen::AngleAxisd(-5.0 * kDegree, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(35.0 * kDegree, Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(10.0 * kDegree, Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
  const Eigen::Vector3d position(20, -10, 800);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> spread(-0.2, 0.2);
  int hits = 0, shadowed = 0, clear = 0;
  for (int i = 0; i < 3000; ++i) {
    // Camera rays towards the head, and shadow rays from a projector 200 mm to the side that
    // stop short of a point behind the head (some pass it, some are blocked).
    const Eigen::Vector3d d = Eigen::Vector3d(spread(rng), spread(rng), 1.0).normalized();
    const auto truth = bruteForceNearest(mesh, rotation, position, Eigen::Vector3d::Zero(), d, 1e-6, 1e9);
    capture::Hit hit;
    const bool found = (*scene)->intersect({Eigen::Vector3d::Zero(), d}, 1e-6, 1e9, &hit);
    ASSERT_EQ(found, truth.has_value()) << "camera ray " << i;
    if (found) {
      EXPECT_EQ(hit.t, *truth) << "camera ray " << i;  // the same arithmetic: bit-identical
      EXPECT_NEAR(hit.normal.norm(), 1.0, 1e-12);
      EXPECT_LE(hit.normal.dot(d), 0.0);  // faces the ray's origin
      ++hits;
    }
    const Eigen::Vector3d projector(200, 0, 0);
    const Eigen::Vector3d target = 900.0 * d;
    const Eigen::Vector3d to_target = target - projector;
    const double length = spread(rng) > 0.0 ? to_target.norm() : 0.5 * to_target.norm();
    const Eigen::Vector3d l = to_target.normalized();
    const bool blocked = bruteForceNearest(mesh, rotation, position, projector, l, 1e-6, length).has_value();
    ASSERT_EQ((*scene)->occluded({projector, l}, 1e-6, length), blocked) << "shadow ray " << i;
    ++(blocked ? shadowed : clear);
  }
  // The rays exercised every outcome.
  EXPECT_GT(hits, 300);
  EXPECT_GT(shadowed, 300);
  EXPECT_GT(clear, 300);
}

TEST(SceneRays, AnalyticShapesShadowOnlyWithinTheRayLength) {
  auto spec = capture::parseSceneSpec("plane at=0,0,1000; sphere r=100 at=0,0,700; box size=50,50,50 at=300,0,800");
  ASSERT_TRUE(spec.isOk()) << spec.status().message();
  auto scene = capture::Scene::build(*spec, 0);
  ASSERT_TRUE(scene.isOk()) << scene.status().message();
  const capture::Ray axis{Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ()};
  EXPECT_FALSE((*scene)->occluded(axis, 1e-6, 599.0));  // stops before the sphere (front at 600)
  EXPECT_TRUE((*scene)->occluded(axis, 1e-6, 601.0));
  const capture::Ray beside{Eigen::Vector3d(300, 0, 0), Eigen::Vector3d::UnitZ()};
  EXPECT_FALSE((*scene)->occluded(beside, 1e-6, 774.0));  // the box's front face is at 775
  EXPECT_TRUE((*scene)->occluded(beside, 1e-6, 776.0));
  const capture::Ray wall_only{Eigen::Vector3d(-500, 400, 0), Eigen::Vector3d::UnitZ()};
  EXPECT_FALSE((*scene)->occluded(wall_only, 1e-6, 999.0));
  EXPECT_TRUE((*scene)->occluded(wall_only, 1e-6, 1001.0));
}

}  // namespace
}  // namespace fringe
