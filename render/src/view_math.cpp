// See view_math.h.
#include "fringe/render/view_math.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <tuple>
#include <utility>

namespace fringe::render {

const char* toString(ColourMode mode) {
  switch (mode) {
    case ColourMode::kTexture:
      return "texture";
    case ColourMode::kDepth:
      return "depth";
    case ColourMode::kConfidence:
      return "confidence";
  }
  return "?";
}

std::array<uint8_t, 3> depthColour(float t) {
  static constexpr float kStops[5][3] = {
      {0, 0, 255}, {0, 255, 255}, {0, 255, 0}, {255, 255, 0}, {255, 0, 0}};
  if (!(t > 0.0f)) t = 0.0f;  // NaN too
  if (t > 1.0f) t = 1.0f;
  const float x = t * 4.0f;
  const int i = std::min(3, int(x));
  const float f = x - float(i);
  std::array<uint8_t, 3> out{};
  for (int c = 0; c < 3; ++c) {
    const float v = kStops[i][c] + f * (kStops[i + 1][c] - kStops[i][c]);
    out[std::size_t(c)] = uint8_t(std::lround(v));
  }
  return out;
}

Fit fitLens(const decode::LensModel& lens, int window_width, int window_height) {
  Fit fit;
  fit.scale =
      std::min(float(window_width) / float(lens.width), float(window_height) / float(lens.height));
  fit.offset_x = 0.5f * (float(window_width) - fit.scale * float(lens.width));
  fit.offset_y = 0.5f * (float(window_height) - fit.scale * float(lens.height));
  return fit;
}

ModelFraming frameModel(const std::vector<Eigen::Vector3f>& positions, int width, int height) {
  ModelFraming f;
  decode::LensModel& lens = f.lens;
  lens.width = width;
  lens.height = height;
  lens.cx = 0.5 * (width - 1);
  lens.cy = 0.5 * (height - 1);
  lens.fx = lens.fy = height;  // about 53 degrees vertically, unless the model asks otherwise
  if (positions.empty()) {
    f.z_min = 0;
    f.z_max = 1;
    return f;
  }
  float max_tan_x = 0, max_tan_y = 0;
  bool in_front = true;
  for (const Eigen::Vector3f& p : positions) {
    if (p.z() > 0) {
      max_tan_x = std::max(max_tan_x, std::fabs(p.x() / p.z()));
      max_tan_y = std::max(max_tan_y, std::fabs(p.y() / p.z()));
    } else {
      in_front = false;
    }
  }
  // Every point inside 90 % of the window; wider than 120 degrees is not a camera's view.
  const double fit_x = max_tan_x > 0 ? 0.45 * width / max_tan_x : 1e9;
  const double fit_y = max_tan_y > 0 ? 0.45 * height / max_tan_y : 1e9;
  const double focal = std::min({fit_x, fit_y, 20.0 * height});
  // Every 1 in `stride` positions: enough for percentiles, bounded work for huge models.
  const std::size_t stride = std::max<std::size_t>(1, positions.size() / 200000);
  auto percentiles = [&](int axis, float sign, float shift, std::size_t divisor) {
    std::vector<float> v;
    v.reserve(positions.size() / stride + 1);
    for (std::size_t i = 0; i < positions.size(); i += stride)
      v.push_back(sign * positions[i][axis] + shift);
    std::sort(v.begin(), v.end());
    return std::pair<float, float>(v[v.size() / divisor], v[v.size() - 1 - v.size() / divisor]);
  };
  if (in_front && focal >= 0.29 * height) {
    lens.fx = lens.fy = focal;
  } else {
    // The OpenGL convention (y up, seen from +z) turned into the camera's (y down, looking
    // along +z); the bulk of the model (0.5th to 99.5th percentile, so stray points do not shrink
    // it) centred in view.
    f.rotation = Eigen::Vector3f(1, -1, -1).asDiagonal();
    Eigen::Vector3f lo, hi;
    for (int axis = 0; axis < 3; ++axis) {
      const auto [a, b] = percentiles(axis, axis == 0 ? 1.0f : -1.0f, 0.0f, 200);
      lo[axis] = a;
      hi[axis] = b;
    }
    const Eigen::Vector3f centre = 0.5f * (lo + hi), half = 0.5f * (hi - lo);
    const double fit = std::max(double(half.x()) * lens.fx / (0.45 * width),
                                double(half.y()) * lens.fy / (0.45 * height));
    double distance = double(half.z()) + fit;
    if (!(distance > 1.05 * double(half.z()))) distance = 1.05 * double(half.z());
    if (!(distance > 0)) distance = std::max(1.0, double(centre.norm()));  // a single point
    f.offset = Eigen::Vector3f(0, 0, float(distance)) - centre;
  }
  const float z_sign = f.rotation(2, 2);
  std::tie(f.z_min, f.z_max) = percentiles(2, z_sign, f.offset.z(), 50);
  if (!(f.z_max > f.z_min)) f.z_max = f.z_min + std::max(1e-3f, 0.01f * std::fabs(f.z_min));
  return f;
}

Eigen::Matrix4f projectionFromLens(const decode::LensModel& lens, int window_width,
                                   int window_height, float scale, float offset_x, float offset_y,
                                   float near_mm, float far_mm) {
  // Window coordinate of the pixel centre (u, v): x = offset + scale (u + 0.5); OpenCV's pixel
  // coordinates put u at the pixel's centre. Then to NDC, with y up.
  const float w = float(window_width), h = float(window_height);
  const float fx = scale * float(lens.fx), fy = scale * float(lens.fy);
  const float s = scale * float(lens.skew);
  const float cx = offset_x + scale * (float(lens.cx) + 0.5f);
  const float cy = offset_y + scale * (float(lens.cy) + 0.5f);
  Eigen::Matrix4f p = Eigen::Matrix4f::Zero();
  p(0, 0) = 2.0f * fx / w;
  p(0, 1) = 2.0f * s / w;
  p(0, 2) = 2.0f * cx / w - 1.0f;
  p(1, 1) = -2.0f * fy / h;
  p(1, 2) = 1.0f - 2.0f * cy / h;
  p(2, 2) = (far_mm + near_mm) / (far_mm - near_mm);
  p(2, 3) = -2.0f * far_mm * near_mm / (far_mm - near_mm);
  p(3, 2) = 1.0f;
  return p;
}

void OrbitCamera::reset(float target_depth_mm) {
  target_ = target_depth_mm;
  distance_ = target_depth_mm;
  yaw_ = pitch_ = 0.0f;
  pan_x_ = pan_y_ = 0.0f;
}

void OrbitCamera::rotate(float dx, float dy) {
  constexpr float kRadiansPerPixel = 0.3f * 3.14159265f / 180.0f;
  yaw_ += dx * kRadiansPerPixel;
  pitch_ = std::clamp(pitch_ - dy * kRadiansPerPixel, -1.55f, 1.55f);
}

void OrbitCamera::zoom(float steps) {
  distance_ = std::clamp(distance_ * std::pow(0.9f, steps), 10.0f, 100000.0f);
}

void OrbitCamera::pan(float dx, float dy, float focal_px) {
  const float mm_per_px = distance_ / std::max(1.0f, focal_px);
  pan_x_ += dx * mm_per_px;
  pan_y_ += dy * mm_per_px;
}

Eigen::Matrix4f OrbitCamera::view() const {
  // Rotate the scene about the target, then place the target `distance` in front of the eye.
  const Eigen::Affine3f around = Eigen::Translation3f(pan_x_, pan_y_, distance_) *
                                 Eigen::AngleAxisf(pitch_, Eigen::Vector3f::UnitX()) *
                                 Eigen::AngleAxisf(-yaw_, Eigen::Vector3f::UnitY()) *
                                 Eigen::Translation3f(0, 0, -target_);
  return around.matrix();
}

}  // namespace fringe::render
