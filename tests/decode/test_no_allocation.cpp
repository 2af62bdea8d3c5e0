// Steady-state decoding allocates nothing: the second and later decodes of same-size frames
// reuse every buffer. Counts calls of the global operator new in this test binary.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "fringe/capture/synthetic_fringes.h"
#include "fringe/decode/decoder.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, std::align_val_t align) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  const std::size_t a = static_cast<std::size_t>(align);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t align) { return operator new(size, align); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace fringe::decode {
namespace {

TEST(NoAllocation, SteadyStateDecodeDoesNotAllocate) {
  capture::SyntheticOptions o;
  o.shape = capture::SyntheticShape::kTwoObjects;  // several regions: the unwrapper's slow path
  auto cap = capture::renderSyntheticFringes(o);
  ASSERT_TRUE(cap);
  const FrameTriplet<uint8_t> frames = {cap->frames8[0].cview(), cap->frames8[1].cview(), cap->frames8[2].cview()};
  for (const auto mode : {UnwrapMode::kQuality, UnwrapMode::kFast}) {
    DecodeOptions options;
    options.unwrap.mode = mode;
    ThreePhaseDecoder decoder(options);
    ASSERT_TRUE(decoder.decode(frames).isOk());  // sizes the buffers
    ASSERT_TRUE(decoder.decode(frames).isOk());
    const long before = g_allocations.load();
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(decoder.decode(frames).isOk());
    EXPECT_EQ(g_allocations.load() - before, 0) << toString(mode);
  }
}

}  // namespace
}  // namespace fringe::decode
