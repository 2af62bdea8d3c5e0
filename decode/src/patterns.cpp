// Three-phase pattern generation with optional gamma pre-compensation.
#include "fringe/decode/patterns.h"

#include <cmath>
#include <numbers>
#include <sstream>

namespace fringe::decode {

std::vector<std::string> PatternOptions::check() const {
  std::vector<std::string> problems;
  if (width < 1 || width > 16384) problems.push_back("width must be 1..16384 pixels");
  if (height < 1 || height > 16384) problems.push_back("height must be 1..16384 pixels");
  if (!std::isfinite(period) || period < 3.0) {
    problems.push_back("period must be at least 3 projector pixels");
  } else {
    const int extent = orientation == FringeOrientation::kVertical ? width : height;
    if (period > 4.0 * extent) problems.push_back("period is more than 4x the pattern extent");
  }
  if (!std::isfinite(gamma) || gamma < 0.1 || gamma > 10.0) {
    problems.push_back("gamma must be between 0.1 and 10");
  }
  if (bit_depth != 8 && bit_depth != 16) problems.push_back("bit depth must be 8 or 16");
  return problems;
}

double patternIntensity(const PatternOptions& options, int step, double x, double y) {
  const double u = options.orientation == FringeOrientation::kVertical ? x : y;
  const double phase = 2.0 * std::numbers::pi * u / options.period -
                       double(step - 1) * 2.0 * std::numbers::pi / 3.0;
  const double linear = 0.5 + 0.5 * std::cos(phase);
  return options.gamma == 1.0 ? linear : std::pow(linear, 1.0 / options.gamma);
}

namespace {

template <typename T>
Result<std::array<Image<T>, 3>> generate(const PatternOptions& options, double max_value) {
  const auto problems = options.check();
  if (!problems.empty()) return invalidArgument("pattern options: " + joinProblems(problems));
  std::array<Image<T>, 3> patterns;
  for (int step = 0; step < 3; ++step) {
    Image<T>& image = patterns[std::size_t(step)];
    image.reset(options.width, options.height);
    // Fringes vary along one axis only: compute one line and replicate it.
    const bool vertical = options.orientation == FringeOrientation::kVertical;
    const int extent = vertical ? options.width : options.height;
    std::vector<T> line(static_cast<std::size_t>(extent));
    for (int u = 0; u < extent; ++u) {
      const double v = patternIntensity(options, step, vertical ? u : 0, vertical ? 0 : u);
      line[std::size_t(u)] = T(std::lround(v * max_value));
    }
    for (int y = 0; y < options.height; ++y) {
      T* row = image.row(y);
      for (int x = 0; x < options.width; ++x) row[x] = vertical ? line[std::size_t(x)] : line[std::size_t(y)];
    }
  }
  return patterns;
}

}  // namespace

Result<std::array<Image<uint8_t>, 3>> generateThreePhasePatterns8(const PatternOptions& options) {
  return generate<uint8_t>(options, 255.0);
}

Result<std::array<Image<uint16_t>, 3>> generateThreePhasePatterns16(const PatternOptions& options) {
  return generate<uint16_t>(options, 65535.0);
}

}  // namespace fringe::decode
