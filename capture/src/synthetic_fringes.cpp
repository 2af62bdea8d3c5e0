// Synthetic fringe captures with ground-truth phase.
#include "fringe/capture/synthetic_fringes.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

namespace fringe::capture {

const char* toString(SyntheticShape shape) {
  switch (shape) {
    case SyntheticShape::kPlane:
      return "plane";
    case SyntheticShape::kSphere:
      return "sphere";
    case SyntheticShape::kSteps:
      return "steps";
    case SyntheticShape::kTwoObjects:
      return "two-objects";
  }
  return "?";
}

Result<SyntheticShape> parseSyntheticShape(std::string_view name) {
  for (auto s : {SyntheticShape::kPlane, SyntheticShape::kSphere, SyntheticShape::kSteps,
                 SyntheticShape::kTwoObjects}) {
    if (name == toString(s)) return s;
  }
  return invalidArgument("unknown scene '" + std::string(name) +
                         "' (expected plane, sphere, steps or two-objects)");
}

std::vector<std::string> SyntheticOptions::check() const {
  std::vector<std::string> problems;
  if (width < 8 || height < 8 || width > 16384 || height > 16384) {
    problems.push_back("size must be 8..16384 pixels each way");
  }
  if (!(period_pixels >= 3.0)) problems.push_back("fringe period must be at least 3 pixels");
  if (!(noise_sigma >= 0.0 && noise_sigma <= 100.0))
    problems.push_back("noise sigma must be 0..100 grey levels");
  if (bit_depth != 8 && bit_depth != 16) problems.push_back("bit depth must be 8 or 16");
  if (!(amplitude >= 0.0) || !(offset >= 0.0) || !(ambient >= 0.0)) {
    problems.push_back("light levels must be >= 0");
  }
  return problems;
}

namespace {

// Relief in radians and whether the pixel is lit by the projector (inside an object).
struct Surface {
  double relief;
  uint8_t region;
};

Surface surfaceAt(const SyntheticOptions& o, double x, double y) {
  const double w = o.width;
  const double h = o.height;
  const double nx = (x - 0.5 * w) / (0.5 * std::min(w, h));  // -1..1 on the short side
  const double ny = (y - 0.5 * h) / (0.5 * std::min(w, h));
  auto cap = [&](double cx, double cy, double radius) {
    const double r2 = ((nx - cx) * (nx - cx) + (ny - cy) * (ny - cy)) / (radius * radius);
    return r2 < 1.0 ? std::sqrt(1.0 - r2) : -1.0;
  };
  switch (o.shape) {
    case SyntheticShape::kPlane:
      return {o.relief_radians * 0.25 * (nx + 0.5 * ny), 1};
    case SyntheticShape::kSphere: {
      const double c = cap(0.0, 0.0, 0.8);
      return {c > 0.0 ? o.relief_radians * c : 0.0, 1};
    }
    case SyntheticShape::kSteps: {
      const double terrace = nx < -0.35 ? 0.0 : (nx < 0.35 ? 1.0 : 2.0);
      return {2.0 * terrace + 0.1 * o.relief_radians * ny, 1};
    }
    case SyntheticShape::kTwoObjects: {
      const double a = cap(-0.55, 0.0, 0.4);
      if (a > 0.0) return {o.relief_radians * a, 1};
      const double b = cap(0.55, 0.1, 0.35);
      if (b > 0.0) return {0.7 * o.relief_radians * b, 2};
      return {0.0, 0};
    }
  }
  return {0.0, 0};
}

}  // namespace

Result<SyntheticCapture> renderSyntheticFringes(const SyntheticOptions& o) {
  const auto problems = o.check();
  if (!problems.empty()) return invalidArgument("synthetic scene: " + joinProblems(problems));
  SyntheticCapture capture;
  capture.true_phase.reset(o.width, o.height);
  capture.region.reset(o.width, o.height);
  for (auto& f : capture.frames8)
    f.reset(o.bit_depth == 8 ? o.width : 0, o.bit_depth == 8 ? o.height : 0);
  for (auto& f : capture.frames16)
    f.reset(o.bit_depth == 16 ? o.width : 0, o.bit_depth == 16 ? o.height : 0);

  std::mt19937 rng(o.seed);
  std::normal_distribution<double> noise(0.0, o.noise_sigma > 0.0 ? o.noise_sigma : 1.0);
  const double two_pi = 2.0 * std::numbers::pi;
  const double max_code = o.bit_depth == 8 ? 255.0 : 65535.0;
  const double to_code = o.bit_depth == 8 ? 1.0 : 257.0;
  for (int y = 0; y < o.height; ++y) {
    for (int x = 0; x < o.width; ++x) {
      const Surface s = surfaceAt(o, x + 0.5, y + 0.5);
      const double carrier = two_pi * (o.vertical_fringes ? x + 0.5 : y + 0.5) / o.period_pixels;
      // The seed's pattern convention (see decode/patterns.h): the decoded phase falls along
      // the projector axis, so the truth is the negated projector phase.
      const double phase = -(carrier + s.relief);
      capture.region.at(x, y) = s.region;
      capture.true_phase.at(x, y) =
          s.region ? float(phase) : std::numeric_limits<float>::quiet_NaN();
      for (int k = 0; k < 3; ++k) {
        double v = o.ambient;
        if (s.region) v += o.offset + o.amplitude * std::cos(phase + (k - 1) * two_pi / 3.0);
        if (o.noise_sigma > 0.0) v += noise(rng);
        const double code = std::clamp(std::round(v * to_code), 0.0, max_code);
        if (o.bit_depth == 8) {
          capture.frames8[std::size_t(k)].at(x, y) = uint8_t(code);
        } else {
          capture.frames16[std::size_t(k)].at(x, y) = uint16_t(code);
        }
      }
    }
  }
  return capture;
}

}  // namespace fringe::capture
