// Scans of the state byte array for the unwrapper's run extension and neighbour-row walks:
// where does the first byte above (or at most) a limit lie? 16 bytes at a time with SSE2
// (every x86-64) or NEON (every AArch64), a byte at a time elsewhere; all three give the same
// answer, which the unwrap tests check through the fill's results.
#pragma once

#include <cstdint>

#if defined(__SSE2__)
#include <emmintrin.h>
#elif defined(__ARM_NEON)
#include <arm_neon.h>
#endif

namespace fringe::decode::detail {

// Mask with bit i set where p[i] <= limit, for 16 bytes.
#if defined(__SSE2__)
inline unsigned atMostMask16(const uint8_t* p, uint8_t limit) {
  const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
  const __m128i l = _mm_set1_epi8(char(limit));
  return unsigned(_mm_movemask_epi8(_mm_cmpeq_epi8(_mm_min_epu8(v, l), v)));
}
#elif defined(__ARM_NEON)
inline unsigned atMostMask16(const uint8_t* p, uint8_t limit) {
  const uint8x16_t le = vcleq_u8(vld1q_u8(p), vdupq_n_u8(limit));
  // Narrow the 0x00/0xff lanes to one bit each.
  static const uint8_t kBits[16] = {1, 2, 4, 8, 16, 32, 64, 128, 1, 2, 4, 8, 16, 32, 64, 128};
  const uint8x16_t bits = vandq_u8(le, vld1q_u8(kBits));
  const unsigned lo = vaddv_u8(vget_low_u8(bits));
  const unsigned hi = vaddv_u8(vget_high_u8(bits));
  return lo | (hi << 8);
}
#endif

// First i in [from, to) with p[i] > limit, or `to`.
inline int firstAbove(const uint8_t* p, int from, int to, uint8_t limit) {
  int i = from;
#if defined(__SSE2__) || defined(__ARM_NEON)
  for (; i + 16 <= to; i += 16) {
    const unsigned above = ~atMostMask16(p + i, limit) & 0xffffu;
    if (above) return i + __builtin_ctz(above);
  }
#endif
  for (; i < to; ++i) {
    if (p[i] > limit) return i;
  }
  return to;
}

// First i in [from, to) with p[i] <= limit, or `to`.
inline int firstAtMost(const uint8_t* p, int from, int to, uint8_t limit) {
  int i = from;
#if defined(__SSE2__) || defined(__ARM_NEON)
  for (; i + 16 <= to; i += 16) {
    const unsigned at_most = atMostMask16(p + i, limit);
    if (at_most) return i + __builtin_ctz(at_most);
  }
#endif
  for (; i < to; ++i) {
    if (p[i] <= limit) return i;
  }
  return to;
}

// Last i in (to, from] with p[i] > limit scanning down, or `to`: for extending runs leftwards.
inline int lastAboveDown(const uint8_t* p, int from, int to, uint8_t limit) {
  int i = from;
#if defined(__SSE2__) || defined(__ARM_NEON)
  for (; i - 15 > to; i -= 16) {
    const unsigned above = ~atMostMask16(p + i - 15, limit) & 0xffffu;
    if (above) return i - 15 + (31 - __builtin_clz(above));
  }
#endif
  for (; i > to; --i) {
    if (p[i] > limit) return i;
  }
  return to;
}

}  // namespace fringe::decode::detail
