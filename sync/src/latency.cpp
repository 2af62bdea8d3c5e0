// See latency.h.
#include "fringe/sync/latency.h"

#include <algorithm>
#include <cmath>

namespace fringe::sync {
namespace {

double seconds(MonotonicTime t) {
  return double(t.time_since_epoch().count()) * 1e-9;
}

struct Interval {
  double from, to;  // white from..to, flip time (seconds)
};

// White share of [a, b] (flip time).
double whiteShare(const std::vector<Interval>& white, double a, double b) {
  double covered = 0;
  // Intervals are sorted; find the first that may overlap.
  auto it = std::lower_bound(white.begin(), white.end(), a,
                             [](const Interval& w, double t) { return w.to < t; });
  for (; it != white.end() && it->from < b; ++it) {
    covered += std::max(0.0, std::min(b, it->to) - std::max(a, it->from));
  }
  return covered / (b - a);
}

double cost(const std::vector<Interval>& white, const std::vector<double>& t,
            const std::vector<double>& f, double exposure, double latency, std::size_t begin,
            std::size_t end) {
  double sum = 0;
  for (std::size_t i = begin; i < end; ++i) {
    const double start = t[i] - latency;
    const double d = f[i] - whiteShare(white, start, start + exposure);
    sum += d * d;
  }
  return sum;
}

// The latency in [lo, hi] minimising the cost over frames [begin, end): a scan, then a finer
// one around the best.
double fit(const std::vector<Interval>& white, const std::vector<double>& t,
           const std::vector<double>& f, double exposure, double lo, double hi, std::size_t begin,
           std::size_t end, double* best_cost) {
  double best = lo, best_c = 1e300;
  for (double step : {1e-4, 1e-5}) {
    const double a = step == 1e-4 ? lo : std::max(lo, best - 2e-4);
    const double b = step == 1e-4 ? hi : std::min(hi, best + 2e-4);
    for (double l = a; l <= b + 1e-12; l += step) {
      const double c = cost(white, t, f, exposure, l, begin, end);
      if (c < best_c - 1e-12) {
        best_c = c;
        best = l;
      }
    }
  }
  if (best_cost) *best_cost = best_c;
  return best;
}

}  // namespace

std::vector<std::string> LatencyOptions::check() const {
  std::vector<std::string> e;
  if (!(exposure_s > 0 && exposure_s < 1))
    e.push_back("the exposure must be above 0 and below 1 s");
  if (!(max_latency_s > 0 && max_latency_s <= 2))
    e.push_back("the latency scan must end within 2 s");
  return e;
}

Result<LatencyEstimate> estimateLatency(const std::vector<FlashFrame>& frames,
                                        const std::vector<FlashFlip>& flips,
                                        const LatencyOptions& options) {
  if (const auto e = options.check(); !e.empty()) return invalidArgument("latency: " + joinProblems(e));
  if (frames.size() < 10) return badInput("latency: fewer than 10 camera frames to measure with");
  if (flips.size() < 4) return badInput("latency: fewer than 4 flash flips");
  LatencyEstimate est;
  std::vector<double> levels;
  for (const auto& f : frames) levels.push_back(f.brightness);
  std::sort(levels.begin(), levels.end());
  est.black = levels[levels.size() / 10];
  est.white = levels[levels.size() * 9 / 10];
  const double contrast = est.white - est.black;
  if (!(contrast > 0.02 * std::max(1.0, est.white))) {
    return badInput(
        "latency: the camera does not see the flashes (black and white frames differ "
        "by " +
        std::to_string(contrast) +
        " grey levels): is the projected screen in "
        "view and lit, is the exposure long enough?");
  }
  std::vector<Interval> white;
  std::vector<double> edges;
  for (std::size_t i = 0; i < flips.size(); ++i) {
    if (i > 0 && flips[i].white != flips[i - 1].white) edges.push_back(seconds(flips[i].recorded));
    if (!flips[i].white) continue;
    const double from = seconds(flips[i].recorded);
    double to = 1e300;
    for (std::size_t j = i + 1; j < flips.size(); ++j) {
      if (!flips[j].white) {
        to = seconds(flips[j].recorded);
        break;
      }
    }
    if (!white.empty() && white.back().to >= from) continue;  // still the same white run
    white.push_back({from, to});
  }
  std::vector<double> t, f;
  for (const auto& fr : frames) {
    t.push_back(seconds(fr.timestamp));
    f.push_back(std::clamp((fr.brightness - est.black) / contrast, 0.0, 1.0));
  }
  double total_cost = 0;
  est.latency_s =
      fit(white, t, f, options.exposure_s, 0.0, options.max_latency_s, 0, t.size(), &total_cost);
  est.rms_residual = std::sqrt(total_cost / double(t.size()));
  // Per edge: the frames within half a flash run of it (on the camera's clock).
  std::vector<double> per_edge;
  for (std::size_t k = 0; k < edges.size(); ++k) {
    const double at = edges[k] + est.latency_s;
    const double half_run = 0.5 * std::min(k > 0 ? edges[k] - edges[k - 1] : 1.0,
                                           k + 1 < edges.size() ? edges[k + 1] - edges[k] : 1.0);
    const auto b = std::size_t(std::lower_bound(t.begin(), t.end(), at - half_run) - t.begin());
    const auto e = std::size_t(std::lower_bound(t.begin(), t.end(), at + half_run) - t.begin());
    if (e <= b) continue;
    ++est.edges;
    bool across = false;
    for (std::size_t i = b; i < e; ++i) across = across || (f[i] > 0.05 && f[i] < 0.95);
    if (!across) continue;
    ++est.edges_measured;
    per_edge.push_back(fit(white, t, f, options.exposure_s,
                           std::max(0.0, est.latency_s - 0.3 * half_run),
                           est.latency_s + 0.3 * half_run, b, e, nullptr));
  }
  if (per_edge.size() >= 2) {
    double mean = 0;
    for (double v : per_edge) mean += v;
    mean /= double(per_edge.size());
    double var = 0;
    for (double v : per_edge) var += (v - mean) * (v - mean);
    est.spread_s = std::sqrt(var / double(per_edge.size() - 1));
  }
  if (est.edges_measured == 0) {
    return badInput(
        "latency: no camera frame was exposed across a flash edge, so the latency is "
        "only bounded, not measured: run longer, or run the camera at a rate a little "
        "off the display's");
  }
  return est;
}

}  // namespace fringe::sync
