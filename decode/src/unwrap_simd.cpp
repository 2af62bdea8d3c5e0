// SIMD unwrapping of one row run, the inner loop of both unwrap modes. The definition is
// unwrapRunReference (unwrap.cpp): the fringe order changes by one wherever two neighbouring
// wrapped phases jump by more than pi. Written as a prefix sum of those +-1 steps, the order
// of every pixel follows from one vector pass instead of a carried scalar chain.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "unwrap_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
// Highway must come after foreach_target.
#include <hwy/highway.h>

#include <numbers>

#include "fringe/decode/unwrap.h"

HWY_BEFORE_NAMESPACE();
namespace fringe::decode {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

constexpr float kPi = float(std::numbers::pi);
constexpr float kTwoPi = float(2.0 * std::numbers::pi);

inline int scalarStep(const float* w, int x) {
  const float d = w[x - 1] - w[x];
  return int(d > kPi) - int(d < -kPi);
}

void unwrapRunImpl(const float* HWY_RESTRICT w, float* HWY_RESTRICT u, int begin, int end,
                   int seed, int seed_order) {
  const hn::ScalableTag<float> df;
  const hn::RebindToSigned<decltype(df)> di;
  const int lanes = int(hn::Lanes(df));
  const auto pi = hn::Set(df, kPi);
  const auto minus_pi = hn::Set(df, -kPi);
  const auto two_pi = hn::Set(df, kTwoPi);
  // step[x] for x in (begin, end]: +1 where the phase falls by more than pi, -1 where it rises.
  auto steps = [&](int x) {
    const auto d = hn::Sub(hn::LoadU(df, w + x - 1), hn::LoadU(df, w + x));
    return hn::Sub(hn::VecFromMask(di, hn::RebindMask(di, hn::Lt(d, minus_pi))),
                   hn::VecFromMask(di, hn::RebindMask(di, hn::Gt(d, pi))));
  };

  // Order at `begin` so that the seed gets seed_order: subtract the steps up to the seed.
  int before_seed = 0;
  int x = begin + 1;
  auto sum = hn::Zero(di);
  for (; x + lanes - 1 <= seed; x += lanes) sum = hn::Add(sum, steps(x));
  before_seed += hn::GetLane(hn::SumOfLanes(di, sum));
  for (; x <= seed; ++x) before_seed += scalarStep(w, x);
  const int first_order = seed_order - before_seed;

  u[begin] = w[begin] + kTwoPi * float(first_order);
  const auto iota = hn::Iota(di, 0);
  const auto last_lane = hn::IndicesFromVec(di, hn::Set(di, lanes - 1));
  auto carry = hn::Set(di, first_order);
  x = begin + 1;
  for (; x + lanes - 1 <= end; x += lanes) {
    // Inclusive prefix sum across lanes (Hillis-Steele), then the order carried in.
    auto prefix = steps(x);
    for (int shift = 1; shift < lanes; shift *= 2) {
      const auto from =
          hn::IndicesFromVec(di, hn::Max(hn::Sub(iota, hn::Set(di, shift)), hn::Zero(di)));
      const auto has_source = hn::Gt(iota, hn::Set(di, shift - 1));
      prefix = hn::Add(prefix, hn::IfThenElseZero(has_source, hn::TableLookupLanes(prefix, from)));
    }
    const auto order = hn::Add(carry, prefix);
    hn::StoreU(hn::Add(hn::LoadU(df, w + x), hn::Mul(two_pi, hn::ConvertTo(df, order))), df, u + x);
    carry = hn::TableLookupLanes(order, last_lane);
  }
  int order = hn::GetLane(carry);
  for (; x <= end; ++x) {
    order += scalarStep(w, x);
    u[x] = w[x] + kTwoPi * float(order);
  }
}

}  // namespace HWY_NAMESPACE
}  // namespace fringe::decode
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace fringe::decode {

HWY_EXPORT(unwrapRunImpl);

void unwrapRun(const float* wrapped, float* unwrapped, int begin, int end, int seed,
               int seed_order) {
  HWY_DYNAMIC_DISPATCH(unwrapRunImpl)(wrapped, unwrapped, begin, end, seed, seed_order);
}

}  // namespace fringe::decode
#endif  // HWY_ONCE
