// See view_math.h.
#include "fringe/render/view_math.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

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
