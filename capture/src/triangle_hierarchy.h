// Bounding-volume hierarchy over a triangle mesh: the virtual rig's nearest-hit query for
// camera rays and its any-hit query for shadow rays. Internal to capture/.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "fringe/capture/scene.h"

namespace fringe::capture::detail {

class TriangleHierarchy {
 public:
  // Builds over `mesh` (median splits on the widest centroid axis, up to 4 triangles a leaf).
  // The hierarchy copies what it needs: `mesh` may go away afterwards.
  void build(const TriangleMesh& mesh);

  // Nearest hit with t in (t_min, t_max): its distance and the triangle's unit normal (as
  // wound, not yet facing the ray).
  bool nearest(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min, double t_max, double* t_hit,
               Eigen::Vector3d* normal) const;
  // Whether any triangle is hit with t in (t_min, t_max): a shadow ray stops at the first.
  bool anyHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min, double t_max) const;

 private:
  struct Node {
    // In double, so a ray's slab test needs no conversion; widened by a hair at build time
    // so that rounding in the slab test never prunes a triangle lying on a box face.
    Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
    int first = 0, count = 0;  // leaf: range in triangles_; inner: count 0, first = right child
  };
  // One vertex and the two edges from it, in double (exactly the floats of the mesh).
  struct Triangle {
    Eigen::Vector3d a, e1, e2;
  };
  template <bool kAnyHit>
  bool traverse(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min, double t_max, double* t_hit,
                int* triangle) const;
  int buildNode(int first, int count, const TriangleMesh& mesh, const std::vector<Eigen::Vector3f>& centroids,
                std::vector<int>& order);

  std::vector<Node> nodes_;
  std::vector<Triangle> triangles_;  // in leaf order
};

}  // namespace fringe::capture::detail
