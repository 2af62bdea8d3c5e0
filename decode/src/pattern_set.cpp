// Pattern sets for the absolute methods; see pattern_set.h.
#include "fringe/decode/pattern_set.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace fringe::decode {

const char* toString(AbsoluteMethod method) {
  switch (method) {
    case AbsoluteMethod::kGeometric: return "geometric";
    case AbsoluteMethod::kGrayCode: return "graycode";
    case AbsoluteMethod::kMultiFrequency: return "multifrequency";
    case AbsoluteMethod::kMarker: return "marker";
    case AbsoluteMethod::kTracked: return "tracked";
  }
  return "?";
}

std::optional<AbsoluteMethod> parseAbsoluteMethod(std::string_view text) {
  if (text == "geometric") return AbsoluteMethod::kGeometric;
  if (text == "graycode") return AbsoluteMethod::kGrayCode;
  if (text == "multifrequency") return AbsoluteMethod::kMultiFrequency;
  if (text == "marker") return AbsoluteMethod::kMarker;
  if (text == "tracked") return AbsoluteMethod::kTracked;
  return std::nullopt;
}

std::vector<double> defaultPeriods(int extent, double period) {
  const double coarse = 1.1 * extent;
  return {coarse, std::sqrt(coarse * period), period};
}

std::vector<std::string> PatternSetSpec::check() const {
  std::vector<std::string> problems;
  if (projector_width < 8 || projector_width > 16384 || projector_height < 8 || projector_height > 16384) {
    problems.push_back("projector size must be 8..16384 pixels each way");
  }
  if (!std::isfinite(period) || period < 3.0 || period > 65536.0)
    problems.push_back("period must be 3..65536 projector pixels");
  for (const auto& p : precompensation.check()) problems.push_back("pre-compensation: " + p);
  if (hasMarker(method) && std::isfinite(period) && period * 5.0 > extent()) {
    problems.push_back(std::string("the ") + toString(method) + " method needs at least 5 fringes across the pattern (period <= " +
                       std::to_string(extent() / 5) + " px)");
  }
  if (marker_spacing != 0 && (marker_spacing < kMinMarkerSpacing || marker_spacing > 4096)) {
    problems.push_back("marker spacing must be 0 (one stripe) or " + std::to_string(kMinMarkerSpacing) +
                       "..4096 fringes");
  }
  if (marker_families < 1 || marker_families > kMaxMarkerFamilies) {
    problems.push_back("marker families must be 1.." + std::to_string(kMaxMarkerFamilies));
  } else if (marker_families > 1 && marker_spacing < 2 * marker_families) {
    problems.push_back(std::to_string(marker_families) + " marker families need a marker spacing of at least " +
                       std::to_string(std::max(kMinMarkerSpacing, 2 * marker_families)) + " fringes");
  }
  if (method == AbsoluteMethod::kMultiFrequency && !periods.empty()) {
    if (periods.size() < 2) problems.push_back("multi-frequency needs at least 2 periods");
    if (periods.front() < extent()) {
      problems.push_back("the coarsest period must cover the pattern (>= " + std::to_string(extent()) + " px)");
    }
    for (std::size_t i = 0; i < periods.size(); ++i) {
      if (!std::isfinite(periods[i]) || periods[i] < 3.0) {
        problems.push_back("every period must be at least 3 px");
        break;
      }
      if (i > 0 && !(periods[i] < periods[i - 1] && periods[i - 1] / periods[i] <= 20.0)) {
        problems.push_back("periods must fall, each at most 20x finer than the one before");
        break;
      }
    }
  }
  return problems;
}

int PatternSetSpec::grayBits() const {
  const int fringes = int(std::ceil(double(extent()) / period));
  int bits = 0;
  while ((1 << bits) < fringes) ++bits;
  return bits + 1;
}

int PatternSetSpec::markerFringe() const { return int(std::floor(0.5 * extent() / period)); }

std::vector<int> PatternSetSpec::markerFringes(int family) const {
  const int middle = markerFringe();
  if (marker_spacing <= 0) return {middle};
  // Whole stripes only: a stripe cut by the pattern's edge would not be a full-period dip.
  const int fringes = int(std::floor(double(extent()) / period));
  const int shift = marker_families > 1 ? int(std::lround(double(family) * marker_spacing / marker_families)) : 0;
  std::vector<int> stripes;
  for (int n = (middle + shift) % marker_spacing; n < fringes; n += marker_spacing) stripes.push_back(n);
  return stripes;
}

std::vector<double> PatternSetSpec::levels() const {
  if (method != AbsoluteMethod::kMultiFrequency) return {period};
  return periods.empty() ? defaultPeriods(extent(), period) : periods;
}

int PatternSetSpec::frameCount() const {
  switch (method) {
    case AbsoluteMethod::kGeometric: return 3;
    case AbsoluteMethod::kGrayCode: return 3 + grayBits() * (gray_inverse ? 2 : 1);
    case AbsoluteMethod::kMultiFrequency: return 3 * int(levels().size());
    case AbsoluteMethod::kMarker: return 3;
    case AbsoluteMethod::kTracked: return 3;
  }
  return 3;
}

std::string PatternSetSpec::frameName(int index) const {
  if (method == AbsoluteMethod::kMultiFrequency) {
    const auto l = levels();
    char buffer[64];
    std::snprintf(buffer, sizeof(buffer), "p%g-%d", l[std::size_t(index / 3)], index % 3 + 1);
    return buffer;
  }
  if (index < 3) return "phase-" + std::to_string(index + 1);
  const int g = index - 3;
  const int bit = gray_inverse ? g / 2 : g;
  return "gray-" + std::to_string(bit + 1) + (gray_inverse && g % 2 ? "-inverse" : "");
}

double sinusoidValue(double u, double period, int step, const ResponseModel& precompensation) {
  const double phase = 2.0 * std::numbers::pi * u / period - double(step - 1) * 2.0 * std::numbers::pi / 3.0;
  const double linear = 0.5 + 0.5 * std::cos(phase);
  return precompensation.isLinear() ? linear : precompensation.inverse(linear);
}

Result<std::vector<Image<float>>> generatePatternSet(const PatternSetSpec& spec) {
  if (const auto problems = spec.check(); !problems.empty()) {
    return invalidArgument("pattern set: " + joinProblems(problems));
  }
  const bool vertical = spec.orientation == FringeOrientation::kVertical;
  const int extent = spec.extent();
  // One line per frame and stripe family (a single family without the marker).
  const int families = hasMarker(spec.method) ? spec.marker_families : 1;
  std::vector<std::vector<std::vector<float>>> lines;  // [frame][family][u]
  for (double period : spec.levels()) {
    for (int step = 0; step < 3; ++step) {
      std::vector<float> plain(static_cast<std::size_t>(extent));
      for (int u = 0; u < extent; ++u) {
        plain[std::size_t(u)] = float(sinusoidValue(u, period, step, spec.precompensation));
      }
      std::vector<std::vector<float>> by_family(std::size_t(families), plain);
      for (int family = 0; family < families && hasMarker(spec.method); ++family) {
        std::vector<float>& line = by_family[std::size_t(family)];
        for (const int fringe : spec.markerFringes(family)) {
          const int begin = int(std::ceil(fringe * period));
          const int end = int(std::ceil((fringe + 1) * period));
          for (int u = std::max(begin, 0); u < std::min(end, extent); ++u) {
            const double linear = spec.precompensation.evaluate(line[std::size_t(u)]);
            const double lowered = 0.5 + kMarkerContrast * (linear - 0.5);
            line[std::size_t(u)] = float(spec.precompensation.isLinear() ? lowered : spec.precompensation.inverse(lowered));
          }
        }
      }
      lines.push_back(std::move(by_family));
    }
  }
  if (spec.method == AbsoluteMethod::kGrayCode) {
    const int bits = spec.grayBits();
    for (int b = 0; b < bits; ++b) {
      std::vector<float> line(static_cast<std::size_t>(extent)), inverse(line.size());
      for (int u = 0; u < extent; ++u) {
        const int half_period = int(std::floor(2.0 * u / spec.period));
        const int gray = half_period ^ (half_period >> 1);
        const bool on = (gray >> (bits - 1 - b)) & 1;
        line[std::size_t(u)] = on ? 1.0f : 0.0f;
        inverse[std::size_t(u)] = on ? 0.0f : 1.0f;
      }
      lines.push_back({std::move(line)});
      if (spec.gray_inverse) lines.push_back({std::move(inverse)});
    }
  }
  std::vector<Image<float>> frames;
  for (const auto& by_family : lines) {
    Image<float> image(spec.projector_width, spec.projector_height);
    const int last = int(by_family.size()) - 1;
    for (int y = 0; y < spec.projector_height; ++y) {
      float* row = image.row(y);
      if (vertical) {
        const std::vector<float>& line = by_family[std::size_t(std::min(last, spec.markerFamilyAt(y)))];
        std::copy(line.begin(), line.end(), row);
      } else {
        for (int x = 0; x < spec.projector_width; ++x)
          row[x] = by_family[std::size_t(std::min(last, spec.markerFamilyAt(x)))][std::size_t(y)];
      }
    }
    frames.push_back(std::move(image));
  }
  return frames;
}

Image<uint8_t> quantizePattern(const Image<float>& pattern) {
  Image<uint8_t> out(pattern.width(), pattern.height());
  for (std::size_t i = 0; i < pattern.pixelCount(); ++i) {
    out.data()[i] = uint8_t(std::lround(std::clamp(pattern.data()[i], 0.0f, 1.0f) * 255.0f));
  }
  return out;
}

std::vector<Image<uint8_t>> quantizePatterns(const std::vector<Image<float>>& patterns) {
  std::vector<Image<uint8_t>> out;
  out.reserve(patterns.size());
  for (const auto& p : patterns) out.push_back(quantizePattern(p));
  return out;
}

}  // namespace fringe::decode
