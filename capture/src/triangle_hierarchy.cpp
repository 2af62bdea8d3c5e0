// Triangle hierarchy: ordered traversal (the nearer child first, so the nearest hit found early
// prunes the rest) and Moller-Trumbore triangle tests in double precision.
#include "triangle_hierarchy.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace fringe::capture::detail {
namespace {

constexpr int kLeafTriangles = 4;
constexpr int kStackDepth = 64;

// Entry distance of the ray into the box within [t_min, t_max], or false. A NaN slab distance
// (a ray lying in a face's plane) does not narrow the interval: the test only ever keeps a box.
inline bool enterBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3d& o,
                     const Eigen::Vector3d& inv_d, double t_min, double t_max, double* entry) {
  double t0 = t_min, t1 = t_max;
  for (int a = 0; a < 3; ++a) {
    double ta = (lo[a] - o[a]) * inv_d[a];
    double tb = (hi[a] - o[a]) * inv_d[a];
    if (ta > tb) std::swap(ta, tb);
    if (ta > t0) t0 = ta;
    if (tb < t1) t1 = tb;
  }
  *entry = t0;
  return t0 <= t1;
}

}  // namespace

void TriangleHierarchy::build(const TriangleMesh& mesh) {
  std::vector<int> order(mesh.triangles.size());
  std::iota(order.begin(), order.end(), 0);
  std::vector<Eigen::Vector3f> centroids(mesh.triangles.size());
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    const auto& t = mesh.triangles[i];
    centroids[i] = (mesh.vertices[std::size_t(t[0])] + mesh.vertices[std::size_t(t[1])] +
                    mesh.vertices[std::size_t(t[2])]) /
                   3.0f;
  }
  nodes_.clear();
  triangles_.clear();
  if (order.empty()) return;
  nodes_.reserve(2 * order.size() + 1);
  buildNode(0, int(order.size()), mesh, centroids, order);
  triangles_.reserve(order.size());
  for (const int i : order) {
    const auto& t = mesh.triangles[std::size_t(i)];
    const Eigen::Vector3d a = mesh.vertices[std::size_t(t[0])].cast<double>();
    triangles_.push_back({a, mesh.vertices[std::size_t(t[1])].cast<double>() - a,
                          mesh.vertices[std::size_t(t[2])].cast<double>() - a});
  }
}

int TriangleHierarchy::buildNode(int first, int count, const TriangleMesh& mesh,
                                 const std::vector<Eigen::Vector3f>& centroids, std::vector<int>& order) {
  const int index = int(nodes_.size());
  nodes_.push_back(Node{});
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = -lo;
  Eigen::Vector3f clo = lo, chi = hi;
  for (int i = first; i < first + count; ++i) {
    const auto& t = mesh.triangles[std::size_t(order[std::size_t(i)])];
    for (int k = 0; k < 3; ++k) {
      lo = lo.cwiseMin(mesh.vertices[std::size_t(t[k])]);
      hi = hi.cwiseMax(mesh.vertices[std::size_t(t[k])]);
    }
    clo = clo.cwiseMin(centroids[std::size_t(order[std::size_t(i)])]);
    chi = chi.cwiseMax(centroids[std::size_t(order[std::size_t(i)])]);
  }
  const Eigen::Vector3d margin = Eigen::Vector3d::Constant(1e-6 * (1.0 + (hi - lo).cast<double>().norm()));
  nodes_[std::size_t(index)].lo = lo.cast<double>() - margin;
  nodes_[std::size_t(index)].hi = hi.cast<double>() + margin;
  if (count <= kLeafTriangles) {
    nodes_[std::size_t(index)].first = first;
    nodes_[std::size_t(index)].count = count;
    return index;
  }
  int axis = 0;
  const Eigen::Vector3f extent = chi - clo;
  if (extent.y() > extent[axis]) axis = 1;
  if (extent.z() > extent[axis]) axis = 2;
  const int mid = first + count / 2;
  std::nth_element(order.begin() + first, order.begin() + mid, order.begin() + first + count,
                   [&](int a, int b) { return centroids[std::size_t(a)][axis] < centroids[std::size_t(b)][axis]; });
  buildNode(first, mid - first, mesh, centroids, order);
  const int right = buildNode(mid, first + count - mid, mesh, centroids, order);
  nodes_[std::size_t(index)].first = right;
  nodes_[std::size_t(index)].count = 0;
  return index;
}

template <bool kAnyHit>
bool TriangleHierarchy::traverse(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min, double t_max,
                                 double* t_hit, int* triangle) const {
  if (nodes_.empty()) return false;
  const Eigen::Vector3d inv_d = d.cwiseInverse();
  double best = t_max;
  int best_triangle = -1;
  double entry = 0.0;
  if (!enterBox(nodes_[0].lo, nodes_[0].hi, o, inv_d, t_min, best, &entry)) return false;
  // (node, entry distance): a node entered beyond the nearest hit so far is skipped.
  int stack[kStackDepth];
  double stack_entry[kStackDepth];
  int top = 0;
  stack[top] = 0;
  stack_entry[top++] = entry;
  while (top > 0) {
    --top;
    if (stack_entry[top] > best) continue;
    const Node& n = nodes_[std::size_t(stack[top])];
    if (n.count == 0) {
      const int left = int(&n - nodes_.data()) + 1, right = n.first;
      double t_left = 0.0, t_right = 0.0;
      const bool hit_left = enterBox(nodes_[std::size_t(left)].lo, nodes_[std::size_t(left)].hi, o, inv_d, t_min,
                                     best, &t_left);
      const bool hit_right = enterBox(nodes_[std::size_t(right)].lo, nodes_[std::size_t(right)].hi, o, inv_d,
                                      t_min, best, &t_right);
      // A median-split tree over fewer than 2^60 triangles is far shallower than the stack.
      if (hit_left && hit_right) {
        const bool left_first = t_left <= t_right;  // the nearer is pushed last, popped first
        stack[top] = left_first ? right : left;
        stack_entry[top++] = left_first ? t_right : t_left;
        stack[top] = left_first ? left : right;
        stack_entry[top++] = left_first ? t_left : t_right;
      } else if (hit_left || hit_right) {
        stack[top] = hit_left ? left : right;
        stack_entry[top++] = hit_left ? t_left : t_right;
      }
      continue;
    }
    for (int i = n.first; i < n.first + n.count; ++i) {
      const Triangle& tri = triangles_[std::size_t(i)];
      const Eigen::Vector3d p = d.cross(tri.e2);
      const double det = tri.e1.dot(p);
      if (std::fabs(det) < 1e-14) continue;
      const double inv = 1.0 / det;
      const Eigen::Vector3d s = o - tri.a;
      const double u = s.dot(p) * inv;
      if (u < 0.0 || u > 1.0) continue;
      const Eigen::Vector3d q = s.cross(tri.e1);
      const double v = d.dot(q) * inv;
      if (v < 0.0 || u + v > 1.0) continue;
      const double t = tri.e2.dot(q) * inv;
      if (t > t_min && t < best) {
        if constexpr (kAnyHit) return true;
        best = t;
        best_triangle = i;
      }
    }
  }
  if (best_triangle < 0) return false;
  *t_hit = best;
  *triangle = best_triangle;
  return true;
}

bool TriangleHierarchy::nearest(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min, double t_max,
                                double* t_hit, Eigen::Vector3d* normal) const {
  int triangle = -1;
  if (!traverse<false>(o, d, t_min, t_max, t_hit, &triangle)) return false;
  const Triangle& tri = triangles_[std::size_t(triangle)];
  *normal = tri.e1.cross(tri.e2).normalized();
  return true;
}

bool TriangleHierarchy::anyHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min,
                               double t_max) const {
  double t = 0.0;
  int triangle = -1;
  return traverse<true>(o, d, t_min, t_max, &t, &triangle);
}

}  // namespace fringe::capture::detail
