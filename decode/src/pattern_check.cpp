// See pattern_check.h.
#include "fringe/decode/pattern_check.h"

#include <cmath>

namespace fringe::decode {

std::vector<std::string> PatternCheckOptions::check() const {
  std::vector<std::string> errors;
  if (step < 1 || step > 64) errors.push_back("the sampling step must be 1 to 64 pixels");
  if (!(min_modulation >= 0 && min_modulation < 0.5)) {
    errors.push_back("the minimum modulation must be 0 to 0.5");
  }
  if (min_pixels < 1) errors.push_back("at least one sample must be used");
  if (!(accept_correlation > 0 && accept_correlation <= 1)) {
    errors.push_back("the accepted correlation must be above 0 and at most 1");
  }
  if (!(min_margin > 0 && min_margin <= 1.5)) errors.push_back("the margin must be 0 to 1.5");
  if (realign_after < 1 || realign_after > 100) {
    errors.push_back("realign_after must be 1 to 100 frames");
  }
  return errors;
}

const char* checkVerdictName(CheckVerdict verdict) {
  switch (verdict) {
    case CheckVerdict::kConfirmed:
      return "confirmed";
    case CheckVerdict::kContradicted:
      return "contradicted";
    case CheckVerdict::kUnclear:
      return "unclear";
    case CheckVerdict::kLearning:
      return "learning";
    case CheckVerdict::kUnassigned:
      return "unassigned";
  }
  return "?";
}

PatternSelfCheck::PatternSelfCheck(int width, int height, const PatternCheckOptions& options)
    : width_(width), height_(height), options_(options) {
  const std::size_t n = std::size_t((width + options.step - 1) / options.step) *
                        std::size_t((height + options.step - 1) / options.step);
  current_.resize(n);
  for (auto& r : references_) r.resize(n);
}

Result<PatternSelfCheck> PatternSelfCheck::create(int width, int height,
                                                  const PatternCheckOptions& options) {
  const auto errors = options.check();
  if (!errors.empty()) return invalidArgument("pattern self-check: " + joinProblems(errors));
  if (width < 1 || height < 1) return invalidArgument("pattern self-check: empty frames");
  return PatternSelfCheck(width, height, options);
}

void PatternSelfCheck::reset() {
  have_reference_ = {};
  offset_ = 0;
  pending_shift_ = pending_count_ = 0;
}

void PatternSelfCheck::sample(const Frame& frame, std::vector<float>& out) const {
  std::size_t i = 0;
  const int step = options_.step;
  if (frame.info.bit_depth == 8) {
    const auto& img = frame.pixels8;
    for (int y = 0; y < height_; y += step) {
      const uint8_t* row = img.data() + std::size_t(y) * std::size_t(img.width());
      for (int x = 0; x < width_; x += step) out[i++] = float(row[x]) * (1.0f / 255.0f);
    }
  } else {
    const auto& img = frame.pixels16;
    for (int y = 0; y < height_; y += step) {
      const uint16_t* row = img.data() + std::size_t(y) * std::size_t(img.width());
      for (int x = 0; x < width_; x += step) out[i++] = float(row[x]) * (1.0f / 65535.0f);
    }
  }
}

void PatternSelfCheck::classify(PatternCheckResult& r) const {
  // Pearson correlation of (N - A) with each (R_k - A) over the well-modulated samples.
  const float min_b2 = float(options_.min_modulation * options_.min_modulation);
  double sd = 0, sdd = 0;
  std::array<double, 3> sr{}, srr{}, sdr{};
  int n = 0;
  for (std::size_t i = 0; i < current_.size(); ++i) {
    const float r0 = references_[0][i], r1 = references_[1][i], r2 = references_[2][i];
    const float a = (r0 + r1 + r2) * (1.0f / 3.0f);
    const float c0 = r0 - a, c1 = r1 - a, c2 = r2 - a;
    const float b2 = (2.0f / 3.0f) * (c0 * c0 + c1 * c1 + c2 * c2);
    if (b2 < min_b2) continue;
    const double d = double(current_[i] - a);
    const double c[3] = {c0, c1, c2};
    sd += d;
    sdd += d * d;
    for (int k = 0; k < 3; ++k) {
      sr[std::size_t(k)] += c[k];
      srr[std::size_t(k)] += c[k] * c[k];
      sdr[std::size_t(k)] += d * c[k];
    }
    ++n;
  }
  r.pixels = n;
  if (n < options_.min_pixels) return;
  const double dn = double(n);
  const double var_d = sdd - sd * sd / dn;
  int best = -1;
  double best_c = -2, second_c = -2;
  for (int k = 0; k < 3; ++k) {
    const std::size_t kk = std::size_t(k);
    const double var_r = srr[kk] - sr[kk] * sr[kk] / dn;
    const double cov = sdr[kk] - sd * sr[kk] / dn;
    const double corr = var_d > 0 && var_r > 0 ? cov / std::sqrt(var_d * var_r) : 0.0;
    r.correlation[kk] = corr;
    if (corr > best_c) {
      second_c = best_c;
      best_c = corr;
      best = k;
    } else if (corr > second_c) {
      second_c = corr;
    }
  }
  if (best_c >= options_.accept_correlation && best_c - second_c >= options_.min_margin) {
    r.seen = best;
  }
}

PatternCheckResult PatternSelfCheck::check(Frame& frame) {
  PatternCheckResult r;
  const int incoming = frame.info.pattern_index;
  if (incoming < 0 || incoming > 2 || frame.info.pattern_count != 3 || frame.width() != width_ ||
      frame.height() != height_) {
    return r;  // nothing assigned (or not a three-phase frame of this size): nothing to check
  }
  ++stats_.checked;
  r.assigned = (incoming + offset_) % 3;
  sample(frame, current_);
  const auto adopt = [&](int pattern) {
    references_[std::size_t(pattern)].swap(current_);
    have_reference_[std::size_t(pattern)] = true;
  };
  if (!(have_reference_[0] && have_reference_[1] && have_reference_[2])) {
    // Learning the first cycle: the assignment is all there is to go by.
    r.verdict = CheckVerdict::kLearning;
    r.pattern = r.assigned;
    adopt(r.assigned);
    frame.info.pattern_index = r.pattern;
    return r;
  }
  classify(r);
  if (r.seen == r.assigned) {
    r.verdict = CheckVerdict::kConfirmed;
    r.pattern = r.assigned;
    ++stats_.confirmed;
    pending_count_ = 0;
    adopt(r.pattern);
  } else if (r.seen >= 0) {
    r.verdict = CheckVerdict::kContradicted;
    ++stats_.contradicted;
    const int shift = (r.seen - r.assigned + 3) % 3;
    if (pending_count_ > 0 && shift == pending_shift_) {
      ++pending_count_;
    } else {
      pending_shift_ = shift;
      pending_count_ = 1;
    }
    if (pending_count_ >= options_.realign_after) {
      // The same shift, frame after frame: the sequence slipped (a frame dropped or doubled
      // where nothing counted it). Carry on with the shift; this frame is the first in step.
      offset_ = (offset_ + shift) % 3;
      ++stats_.realignments;
      pending_count_ = 0;
      r.pattern = r.seen;
      adopt(r.pattern);
    } else {
      r.pattern = -1;  // excluded until the shift is confirmed (or was a one-off)
    }
  } else {
    r.verdict = CheckVerdict::kUnclear;
    ++stats_.unclear;
    r.pattern = options_.exclude_unclear ? -1 : r.assigned;
  }
  if (r.pattern < 0) ++stats_.excluded;
  frame.info.pattern_index = r.pattern;
  return r;
}

}  // namespace fringe::decode
