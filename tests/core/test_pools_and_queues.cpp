// The pipeline's core parts: pooled objects and their handles, the SPSC frame ring, bounded
// queues and their stated policies; the threaded stress tests also run under TSan in CI.
#include <gtest/gtest.h>

#include <thread>

#include "fringe/core/bounded_queue.h"
#include "fringe/core/counters.h"
#include "fringe/core/frame.h"
#include "fringe/core/spsc_ring.h"

namespace fringe {
namespace {

TEST(Pool, HandlesReturnTheirObjectWhenDropped) {
  FramePool pool = makeFramePool(2, 64, 48, 8);
  EXPECT_EQ(pool.available(), 2u);
  {
    auto a = pool.acquire();
    ASSERT_TRUE(a);
    EXPECT_EQ((*a)->pixels8.width(), 64);
    auto b = pool.acquire();
    ASSERT_TRUE(b);
    EXPECT_FALSE(pool.acquire()) << "exhausted: the caller is told, nothing is allocated";
    FrameHandle moved = std::move(*a);
    EXPECT_FALSE(*a);
    EXPECT_EQ(pool.available(), 0u);
  }
  EXPECT_EQ(pool.available(), 2u);
}

TEST(Pool, SharedReferencesReturnTheObjectWithTheLastOne) {
  FramePool pool = makeFramePool(1, 8, 8, 8);
  auto h = pool.acquire();
  (*h)->info.sequence = 42;
  SharedFrame first = std::move(*h).share();
  SharedFrame second = first;
  SharedFrame third;
  third = second;
  EXPECT_EQ(third->info.sequence, 42u);
  first.reset();
  second.reset();
  EXPECT_EQ(pool.available(), 0u);
  third.reset();
  EXPECT_EQ(pool.available(), 1u);
  auto again = pool.acquire();
  ASSERT_TRUE(again);
}

TEST(SpscRing, RejectsWhenFullAndDrainsAfterClose) {
  SpscRing<int> ring(3);  // rounds up to 4
  EXPECT_EQ(ring.capacity(), 4u);
  for (int i = 0; i < 4; ++i) {
    int v = i;
    EXPECT_TRUE(ring.tryPush(v));
  }
  int extra = 99;
  EXPECT_FALSE(ring.tryPush(extra));
  EXPECT_EQ(extra, 99) << "a refused item stays with the producer";
  EXPECT_EQ(*ring.pop(), 0);
  ring.close();
  for (int i = 1; i < 4; ++i) EXPECT_EQ(*ring.pop(), i);
  EXPECT_FALSE(ring.pop());
}

TEST(BoundedQueue, EachPolicyDoesWhatItSays) {
  BoundedQueue<int> drop(2, QueuePolicy::kDropOldest);
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(drop.push(i));
  EXPECT_EQ(drop.dropped(), 3u);
  EXPECT_EQ(*drop.pop(), 3);
  EXPECT_EQ(*drop.pop(), 4);
  BoundedQueue<int> latest(8, QueuePolicy::kLatestOnly);
  for (int i = 0; i < 5; ++i) latest.push(i);
  EXPECT_EQ(latest.capacity(), 1u);
  EXPECT_EQ(*latest.pop(), 4);
  EXPECT_FALSE(latest.popFor(std::chrono::milliseconds(1)));
  BoundedQueue<int> block(1, QueuePolicy::kBlock);
  block.push(1);
  std::thread producer([&] { EXPECT_TRUE(block.push(2)); });  // waits for room
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(*block.pop(), 1);
  producer.join();
  EXPECT_EQ(*block.pop(), 2);
  EXPECT_EQ(block.dropped(), 0u);
  block.close();
  EXPECT_FALSE(block.push(3));
  EXPECT_FALSE(block.pop());
}

TEST(PoolAndQueueStress, FramesCrossThreadsInOrderAndAllComeBack) {
  // Producer fills pooled frames with their sequence number, the consumer checks order and
  // content and drops them; every frame is either consumed or counted as dropped.
  constexpr uint64_t kFrames = 20000;
  FramePool pool = makeFramePool(6, 32, 8, 8);
  SpscRing<FrameHandle> ring(4);
  EdgeCounters edge;
  std::thread consumer([&] {
    uint64_t last = 0;
    bool first = true;
    while (auto frame = ring.pop()) {
      const uint64_t seq = (*frame)->info.sequence;
      EXPECT_TRUE(first || seq > last);
      EXPECT_EQ((*frame)->pixels8.at(5, 3), uint8_t(seq));
      first = false;
      last = seq;
      edge.consume();
    }
  });
  for (uint64_t s = 0; s < kFrames; ++s) {
    edge.produce();
    auto handle = pool.acquire();
    if (!handle) {
      edge.drop(DropReason::kPoolExhausted);
      continue;
    }
    (*handle)->info.sequence = s;
    (*handle)->pixels8.fill(uint8_t(s));
    if (!ring.tryPush(*handle)) edge.drop(DropReason::kRingFull);
  }
  ring.close();
  consumer.join();
  EXPECT_EQ(edge.consumed + edge.droppedTotal(), kFrames);
  EXPECT_GT(edge.consumed.load(), 0u);
  EXPECT_EQ(pool.available(), pool.size());
}

TEST(PoolAndQueueStress, SharedFramesAcrossManyConsumers) {
  FramePool pool = makeFramePool(8, 16, 4, 8);
  BoundedQueue<SharedFrame> a(3, QueuePolicy::kDropOldest), b(3, QueuePolicy::kBlock);
  std::atomic<uint64_t> seen_a{0}, seen_b{0};
  std::thread ta([&] {
    while (auto f = a.pop()) seen_a += (*f)->pixels8.width() == 16 ? 1 : 0;
  });
  std::thread tb([&] {
    while (auto f = b.pop()) seen_b += 1;
  });
  uint64_t sent = 0;
  for (uint64_t s = 0; s < 5000; ++s) {
    auto h = pool.acquire();
    if (!h) {
      std::this_thread::yield();
      continue;
    }
    (*h)->info.sequence = s;
    SharedFrame shared = std::move(*h).share();
    a.push(shared);
    b.push(shared);
    ++sent;
  }
  a.close();
  b.close();
  ta.join();
  tb.join();
  EXPECT_EQ(seen_b.load(), sent);
  EXPECT_EQ(seen_a.load() + a.dropped(), sent);
  EXPECT_EQ(pool.available(), pool.size());
}

}  // namespace
}  // namespace fringe
