// Multilevel quality-guided and scan-line span unwrapping. See unwrap.h for the method.
#include "fringe/decode/unwrap.h"

#include <cassert>
#include <cmath>
#include <algorithm>
#include <cstring>
#include <numbers>

#include "byte_scan.h"
#include "fringe/decode/types.h"

namespace fringe::decode {
namespace {

constexpr float kPi = float(std::numbers::pi);
constexpr float kTwoPi = float(2.0 * std::numbers::pi);
constexpr float kInvTwoPi = float(1.0 / (2.0 * std::numbers::pi));
constexpr uint8_t kMaxBadness = pixel_state::kMaxBadness;

inline bool isValid(uint8_t s) { return s <= kMaxBadness; }

// True when any of the 8 bytes is a valid (not yet unwrapped) state, i.e. below 251.
inline bool wordHasValid(uint64_t word) {
  const uint64_t inverted = ~word;  // byte < 251  <=>  inverted byte > 4
  constexpr uint64_t kOnes = 0x0101010101010101ull;
  return (((inverted + kOnes * (127 - 4)) | inverted) & (kOnes * 128)) != 0;
}

}  // namespace

const char* toString(UnwrapMode mode) { return mode == UnwrapMode::kQuality ? "quality" : "fast"; }

std::vector<std::string> UnwrapOptions::check() const {
  std::vector<std::string> problems;
  if (levels < 2 || levels > 16) problems.push_back("quality levels must be 2..16");
  if (!(band_radians > 0.0 && band_radians <= 2.0)) {
    problems.push_back("quality band width must be 0..2 radians");
  }
  if (min_region_pixels < 1) problems.push_back("minimum region size must be at least 1 pixel");
  return problems;
}

void PhaseUnwrapper::unwrap(ImageView<const float> wrapped, ImageView<const float> modulation,
                            ImageView<uint8_t> state, int best_index,
                            const UnwrapOptions& options, ImageView<float> unwrapped,
                            UnwrapStats* stats, ImageView<int32_t> region_of) {
  assert(wrapped.contiguous() && modulation.contiguous() && state.contiguous() &&
         unwrapped.contiguous());
  wrapped_ = wrapped;
  modulation_ = modulation;
  state_ = state;
  unwrapped_ = unwrapped;
  width_ = wrapped.width();
  height_ = wrapped.height();

  // Absolute bands of badness, band_radians wide; the last takes the rest.
  level_count_ = options.mode == UnwrapMode::kQuality ? options.levels : 1;
  for (int level = 0; level < level_count_; ++level) {
    const double limit = options.band_radians * (level + 1) * double(kBadnessStepsPerRadian);
    threshold_[std::size_t(level)] = uint8_t(std::min(limit, double(kMaxBadness)));
  }
  threshold_[std::size_t(level_count_ - 1)] = kMaxBadness;
  for (int q = 0, level = 0; q < 256; ++q) {
    while (level < level_count_ - 1 && q > threshold_[std::size_t(level)]) ++level;
    level_of_[std::size_t(q)] = uint8_t(level);
  }
  for (auto& stack : stacks_) stack.clear();

  // Reuse the caller's region list so steady-state decoding does not allocate.
  UnwrapStats scratch_stats;
  UnwrapStats& result = stats ? *stats : scratch_stats;
  result.regions.clear();
  result.unwrapped_pixels = result.removed_pixels = 0;
  result.regions_kept = 0;
  const bool label = !region_of.empty() && region_of.width() == width_ && region_of.height() == height_;
  auto finishRegion = [&](int seed_index, uint64_t pixels, bool kept) {
    if (label && kept) {  // runs_ holds the region's runs
      const int32_t index = int32_t(result.regions.size());
      for (const Run& run : runs_) std::fill(region_of.row(run.y) + run.x_begin, region_of.row(run.y) + run.x_end + 1, index);
    }
    result.regions.push_back({seed_index % width_, seed_index / width_, pixels, kept});
    if (kept) {
      result.unwrapped_pixels += pixels;
      ++result.regions_kept;
    } else {
      result.removed_pixels += pixels;
    }
  };
  auto removeRuns = [&](const std::vector<Run>& runs, std::size_t first) {
    for (std::size_t i = first; i < runs.size(); ++i) {
      std::memset(state_.row(runs[i].y) + runs[i].x_begin, pixel_state::kRemoved,
                  std::size_t(runs[i].x_end - runs[i].x_begin + 1));
    }
  };

  // The first region grows from the image's best pixel, which is the best of its region.
  int first_seed = best_index;
  if (first_seed < 0 || !isValid(state_.data()[first_seed])) {
    // Fast mode has no ranking: take the strongest fringe on a sparse grid whose 4-neighbours
    // are valid too.
    float best_modulation = -1.0f;
    first_seed = -1;
    for (int y = 1; y + 1 < height_; y += 8) {
      const uint8_t* s = state_.row(y);
      const float* b = modulation_.row(y);
      for (int x = 1; x + 1 < width_; x += 8) {
        if (isValid(s[x]) && isValid(s[x - 1]) && isValid(s[x + 1]) &&
            isValid(s[x - width_]) && isValid(s[x + width_]) && b[x] > best_modulation) {
          best_modulation = b[x];
          first_seed = y * width_ + x;
        }
      }
    }
  }
  runs_.clear();
  if (first_seed >= 0) {
    const uint64_t pixels = fillRegion(first_seed);
    const bool kept = pixels >= uint64_t(options.min_region_pixels);
    if (!kept) removeRuns(runs_, 0);
    finishRegion(first_seed, pixels, kept);
  }

  // Every other region: find it, label it to find its best pixel, then grow it from there.
  uint8_t* states = state_.data();
  const std::size_t count = std::size_t(width_) * std::size_t(height_);
  std::size_t i = 0;
  while (i < count) {
    if (i + 8 <= count) {
      uint64_t word;
      std::memcpy(&word, states + i, sizeof(word));
      if (!wordHasValid(word)) {
        i += 8;
        continue;
      }
    }
    if (!isValid(states[i])) {
      ++i;
      continue;
    }
    uint64_t pixels = 0;
    const int best = findBestInRegion(int(i), &pixels);
    if (pixels < uint64_t(options.min_region_pixels)) {
      removeRuns(label_runs_, 0);
      finishRegion(best, pixels, false);
    } else {
      runs_.clear();
      const uint64_t filled = fillRegion(best);
      finishRegion(best, filled, true);
    }
    ++i;
  }
}

uint64_t PhaseUnwrapper::fillRegion(int seed_index) {
  const uint8_t seed_state = state_.data()[seed_index];
  stacks_[level_of_[seed_state]].push_back({seed_index, std::nanf("")});
  uint64_t pixels = 0;
  for (int level = 0; level < level_count_; ++level) {
    current_level_ = level;
    pixels += processLevel(level);
  }
  return pixels;
}

void PhaseUnwrapper::pushDeferred(int index, float reference) {
  const int level = level_of_[state_.data()[index]];
  stacks_[level > current_level_ ? level : current_level_].push_back({index, reference});
}

uint64_t PhaseUnwrapper::processLevel(int level) {
  const uint8_t allowed = threshold_[std::size_t(level)];
  std::vector<Seed>& stack = stacks_[level];
  uint64_t pixels = 0;
  while (!stack.empty()) {
    const Seed seed = stack.back();
    stack.pop_back();
    uint8_t* states = state_.data();
    if (states[seed.index] > allowed) continue;  // reached meanwhile by another path
    const int y = seed.index / width_;
    const int x0 = seed.index - y * width_;
    uint8_t* s = state_.row(y);
    const float* w = wrapped_.row(y);
    float* u = unwrapped_.row(y);

    // Run extent: [xl, xr], bounded by bytes above `allowed` (or the image edge).
    const int xl = detail::lastAboveDown(s, x0 - 1, -1, allowed) + 1;
    const int xr = detail::firstAbove(s, x0 + 1, width_, allowed) - 1;

    // Unwrap the run: one rounding at the seed, then integer fringe orders along the row.
    const float w0 = w[x0];
    const int k0 = std::isnan(seed.reference) ? 0
                                              : int(std::nearbyint((seed.reference - w0) * kInvTwoPi));
    unwrapRun(w, u, xl, xr, x0, k0);
    std::memset(s + xl, pixel_state::kUnwrapped, std::size_t(xr - xl + 1));
    runs_.push_back({y, xl, xr});
    pixels += uint64_t(xr - xl + 1);

    // Worse pixels at the run's ends wait for their band.
    if (xl > 0 && isValid(s[xl - 1])) pushDeferred(y * width_ + xl - 1, u[xl]);
    if (xr + 1 < width_ && isValid(s[xr + 1])) pushDeferred(y * width_ + xr + 1, u[xr]);

    // One seed per segment of the rows above and below; a deferred segment gets one seed per
    // change of band so each pixel waits only for its own band.
    for (const int ny : {y - 1, y + 1}) {
      if (ny < 0 || ny >= height_) continue;
      const uint8_t* ns = state_.row(ny);
      const int base = ny * width_;
      // Skip what is already unwrapped or invalid (above kMaxBadness) 16 bytes at a time.
      int x = detail::firstAtMost(ns, xl, xr + 1, kMaxBadness);
      while (x <= xr) {
        const uint8_t v = ns[x];
        if (v <= allowed) {
          stack.push_back({base + x, u[x]});
          x = detail::firstAbove(ns, x + 1, xr + 1, allowed);
        } else if (v <= kMaxBadness) {
          const uint8_t band = level_of_[v];
          pushDeferred(base + x, u[x]);
          do ++x;
          while (x <= xr && ns[x] > allowed && ns[x] <= kMaxBadness && level_of_[ns[x]] == band);
        } else {
          x = detail::firstAtMost(ns, x + 1, xr + 1, kMaxBadness);
        }
      }
    }
  }
  return pixels;
}

int PhaseUnwrapper::findBestInRegion(int start_index, uint64_t* pixels) {
  if (stamps_.width() != width_ || stamps_.height() != height_) {
    stamps_.reset(width_, height_);
    stamps_.fill(0);
    stamp_ = 0;
  }
  if (++stamp_ == 0) {
    stamps_.fill(0);
    stamp_ = 1;
  }
  uint32_t* stamps = stamps_.data();
  const uint8_t* states = state_.data();
  label_stack_.clear();
  label_runs_.clear();
  label_stack_.push_back(start_index);
  int best = start_index;
  uint8_t best_state = states[start_index];
  float best_modulation = modulation_.data()[start_index];
  uint64_t total = 0;
  auto labellable = [&](int index) { return isValid(states[index]) && stamps[index] != stamp_; };
  while (!label_stack_.empty()) {
    const int index = label_stack_.back();
    label_stack_.pop_back();
    if (!labellable(index)) continue;
    const int y = index / width_;
    const int x0 = index - y * width_;
    const int base = y * width_;
    int xl = x0;
    while (xl > 0 && labellable(base + xl - 1)) --xl;
    int xr = x0;
    while (xr + 1 < width_ && labellable(base + xr + 1)) ++xr;
    const float* b = modulation_.row(y);
    for (int x = xl; x <= xr; ++x) {
      stamps[base + x] = stamp_;
      const uint8_t q = states[base + x];
      if (q < best_state || (q == best_state && b[x] > best_modulation)) {
        best = base + x;
        best_state = q;
        best_modulation = b[x];
      }
    }
    label_runs_.push_back({y, xl, xr});
    total += uint64_t(xr - xl + 1);
    for (const int ny : {y - 1, y + 1}) {
      if (ny < 0 || ny >= height_) continue;
      const int nbase = ny * width_;
      int x = xl;
      while (x <= xr) {
        if (labellable(nbase + x)) {
          label_stack_.push_back(nbase + x);
          do ++x;
          while (x <= xr && labellable(nbase + x));
        } else {
          ++x;
        }
      }
    }
  }
  *pixels = total;
  return best;
}

void unwrapRunReference(const float* wrapped, float* unwrapped, int begin, int end, int seed,
                        int seed_order) {
  unwrapped[seed] = wrapped[seed] + kTwoPi * float(seed_order);
  int order = seed_order;
  for (int x = seed + 1; x <= end; ++x) {
    const float d = wrapped[x - 1] - wrapped[x];
    order += int(d > kPi) - int(d < -kPi);
    unwrapped[x] = wrapped[x] + kTwoPi * float(order);
  }
  order = seed_order;
  for (int x = seed - 1; x >= begin; --x) {
    const float d = wrapped[x + 1] - wrapped[x];
    order += int(d > kPi) - int(d < -kPi);
    unwrapped[x] = wrapped[x] + kTwoPi * float(order);
  }
}

double unwrapInconsistency(ImageView<const float> unwrapped, ImageView<const uint8_t> state) {
  uint64_t pairs = 0, bad = 0;
  for (int y = 0; y < unwrapped.height(); ++y) {
    const float* u = unwrapped.row(y);
    const uint8_t* s = state.row(y);
    const float* ud = y + 1 < unwrapped.height() ? unwrapped.row(y + 1) : nullptr;
    const uint8_t* sd = y + 1 < unwrapped.height() ? state.row(y + 1) : nullptr;
    for (int x = 0; x < unwrapped.width(); ++x) {
      if (s[x] != pixel_state::kUnwrapped) continue;
      if (x + 1 < unwrapped.width() && s[x + 1] == pixel_state::kUnwrapped) {
        ++pairs;
        bad += std::fabs(u[x + 1] - u[x]) > kPi;
      }
      if (ud && sd[x] == pixel_state::kUnwrapped) {
        ++pairs;
        bad += std::fabs(ud[x] - u[x]) > kPi;
      }
    }
  }
  return pairs ? double(bad) / double(pairs) : 0.0;
}

}  // namespace fringe::decode
