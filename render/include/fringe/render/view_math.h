// The preview's geometry, free of OpenGL so it is tested on its own: the colour maps, the
// projection that makes the preview start exactly as the camera saw the scene, and the orbit
// camera (PeasyCam's controls: drag rotates about a target, scroll zooms, right-drag pans,
// double-click resets).
//
// Coordinates are the camera's (OpenCV: x right, y down, z forward, mm). Matrices are
// column-major 4x4, as OpenGL takes them.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "fringe/decode/calibration.h"

namespace fringe::render {

enum class ColourMode { kTexture, kDepth, kConfidence };
const char* toString(ColourMode mode);

// The depth and confidence colour map: piecewise linear through five colours at t = 0, 0.25,
// 0.5, 0.75, 1 — blue (0,0,255), cyan (0,255,255), green (0,255,0), yellow (255,255,0), red
// (255,0,0) — near is blue, far is red; t outside [0, 1] is clamped.
std::array<uint8_t, 3> depthColour(float t);

// Clip coordinates from camera coordinates such that a point seen by `lens` at pixel (u, v)
// lands on window pixel (u, v) scaled by `scale` and shifted by (offset_x, offset_y) (window
// pixels, from the top left), for a window of window_width x window_height. Depths outside
// [near_mm, far_mm] are clipped. Distortion is not applied (the depth frame is already in the
// camera's undistorted geometry: Fringe's points are unprojected through the lens model).
Eigen::Matrix4f projectionFromLens(const decode::LensModel& lens, int window_width,
                                   int window_height, float scale, float offset_x, float offset_y,
                                   float near_mm, float far_mm);

// The largest scale that fits a lens image into a window, and the offsets that centre it.
struct Fit {
  float scale = 1, offset_x = 0, offset_y = 0;
};
Fit fitLens(const decode::LensModel& lens, int window_width, int window_height);

// How `fringe view` frames a model file in a window of width x height: a pinhole lens of the
// window's size and an offset added to every position. A model wholly in front of the origin
// (z > 0: Fringe's clouds are in camera coordinates) keeps its coordinates, so it is first
// seen from where the camera saw it, with the focal length that brings every point into view;
// any other model is taken to follow OpenGL's convention (y up, seen from +z), turned into the
// camera's (y down, looking along +z) and moved to sit centred in front of the viewer, far
// enough for the bulk of it to fit the view. The preview draws rotation * p + offset.
// z_min/z_max: the 2nd and 98th percentile of the moved depths (the depth colour range).
struct ModelFraming {
  decode::LensModel lens;
  Eigen::Matrix3f rotation = Eigen::Matrix3f::Identity();
  Eigen::Vector3f offset = Eigen::Vector3f::Zero();
  float z_min = 0, z_max = 0;
};
ModelFraming frameModel(const std::vector<Eigen::Vector3f>& positions, int width, int height);

class OrbitCamera {
 public:
  // The view starts at the camera's own position looking at `target` (a point on its axis).
  void reset(float target_depth_mm);
  // Drag in window pixels: horizontal turns about the vertical axis through the target,
  // vertical tilts; 0.3 degrees per pixel.
  void rotate(float dx, float dy);
  // Scroll steps: each moves 10 % of the way to the target (negative steps move away).
  void zoom(float steps);
  // Right-drag in window pixels, converted to mm at the target's depth with `focal_px`.
  void pan(float dx, float dy, float focal_px);
  // World (camera) coordinates -> eye coordinates (same axis convention).
  Eigen::Matrix4f view() const;
  float targetDepth() const { return target_; }
  float distance() const { return distance_; }

 private:
  float target_ = 1000.0f;             // mm on the camera axis
  float distance_ = 1000.0f;           // eye to target
  float yaw_ = 0.0f, pitch_ = 0.0f;    // radians
  float pan_x_ = 0.0f, pan_y_ = 0.0f;  // mm
};

}  // namespace fringe::render
