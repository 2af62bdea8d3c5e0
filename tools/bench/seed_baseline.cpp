// Plain port of the seed's ThreePhase decoder (Kyle McDonald), as the speed baseline.
#include <algorithm>
#include <cmath>
#include <queue>

#include "baselines.h"
#include "fringe/core/clock.h"

namespace fringe::bench {

SeedTimings runSeedBaseline(const uint8_t* i1, const uint8_t* i2, const uint8_t* i3, int width,
                            int height, float noise_tolerance, float zscale, float zskew,
                            std::vector<float>* unwrapped_cycles) {
  SeedTimings t;
  Stopwatch total, lap;
  const std::size_t n = std::size_t(width) * std::size_t(height);
  std::vector<float> phase(n);
  std::vector<bool> mask(n), process(n);
  const float sqrt3 = std::sqrt(3.0f);
  const float two_pi = 6.2831853f;
  for (std::size_t i = 0; i < n; ++i) {
    const float p1 = i1[i], p2 = i2[i], p3 = i3[i];
    const float sum = p1 + p2 + p3;
    const float range = std::max({p1, p2, p3}) - std::min({p1, p2, p3});
    mask[i] = sum <= 0.0f || range / sum < noise_tolerance;
    process[i] = !mask[i];
    phase[i] = std::atan2(sqrt3 * (p1 - p3), 2.0f * p2 - p1 - p3) / two_pi;
  }
  t.wrap_ms = lap.lapMs();

  // Flood fill from the centre; the queue is ordered by the size of the phase step taken, so
  // smooth paths are followed first.
  using Entry = std::pair<float, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
  const int start = (height / 2) * width + width / 2;
  if (process[std::size_t(start)]) {
    process[std::size_t(start)] = false;
    queue.push({0.0f, start});
  }
  auto visit = [&](float base, int index) {
    if (!process[std::size_t(index)]) return;
    float diff = phase[std::size_t(index)] - (base - std::floor(base));
    if (diff > 0.5f) diff -= 1.0f;
    if (diff < -0.5f) diff += 1.0f;
    phase[std::size_t(index)] = base + diff;
    process[std::size_t(index)] = false;
    queue.push({std::fabs(diff), index});
  };
  while (!queue.empty()) {
    const int index = queue.top().second;
    queue.pop();
    const int x = index % width, y = index / width;
    const float base = phase[std::size_t(index)];
    if (y > 0) visit(base, index - width);
    if (y + 1 < height) visit(base, index + width);
    if (x > 0) visit(base, index - 1);
    if (x + 1 < width) visit(base, index + 1);
  }
  t.unwrap_ms = lap.lapMs();

  std::vector<float> depth(n, 0.0f);
  std::vector<SeedPoint> cloud;
  for (int y = 0; y < height; ++y) {
    const float plane_phase = 0.5f - (float(y) - float(height) / 2.0f) / zskew;
    for (int x = 0; x < width; ++x) {
      const std::size_t i = std::size_t(y) * std::size_t(width) + std::size_t(x);
      if (mask[i] || process[i]) continue;
      depth[i] = (phase[i] - plane_phase) * zscale;
      cloud.push_back({float(x), float(y), depth[i]});
    }
  }
  t.depth_ms = lap.lapMs();
  t.total_ms = total.elapsedMs();
  t.points = cloud.size();
  if (unwrapped_cycles) {
    unwrapped_cycles->assign(n, std::nanf(""));
    for (std::size_t i = 0; i < n; ++i) {
      if (!mask[i] && !process[i]) (*unwrapped_cycles)[i] = phase[i];
    }
  }
  return t;
}

}  // namespace fringe::bench
