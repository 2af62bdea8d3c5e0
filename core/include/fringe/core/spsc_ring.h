// Lock-free single-producer / single-consumer ring, for camera frames from the capture thread
// to the decode stage.
//
// Policy when full: REJECT. tryPush() refuses and hands the item back; the producer decides
// what to drop and counts it (the capture stage drops the incoming frame as "ring full", which
// keeps the frames already queued in order — a sliding window restarts at the gap either way).
// When empty, pop() blocks until an item arrives or close() is called.
//
// Threading: exactly one thread calls tryPush()/close(), exactly one calls tryPop()/pop(). The
// storage is allocated once, in the constructor; push and pop never allocate.
#pragma once

#include <atomic>
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <new>
#include <optional>
#include <utility>
#include <vector>

namespace fringe {

template <typename T>
class SpscRing {
 public:
  // Capacity is rounded up to a power of two.
  explicit SpscRing(std::size_t capacity) {
    std::size_t n = 1;
    while (n < capacity) n <<= 1;
    slots_.resize(n);
    mask_ = n - 1;
  }
  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;

  std::size_t capacity() const { return slots_.size(); }

  // Producer. Returns false, leaving `item` untouched, when the ring is full or closed.
  bool tryPush(T& item) {
    const uint64_t head = head_.load(std::memory_order_relaxed);
    if (closed_.load(std::memory_order_relaxed)) return false;
    if (head - tail_cache_ == slots_.size()) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head - tail_cache_ == slots_.size()) return false;
    }
    slots_[head & mask_] = std::move(item);
    head_.store(head + 1, std::memory_order_release);
    signal_.fetch_add(1, std::memory_order_release);
    signal_.notify_one();
    return true;
  }
  // Producer: no more items; the consumer drains what is queued, then pop() returns nothing.
  void close() {
    closed_.store(true, std::memory_order_release);
    signal_.fetch_add(1, std::memory_order_release);
    signal_.notify_all();
  }

  // Consumer, non-blocking.
  std::optional<T> tryPop() {
    const uint64_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_cache_) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (tail == head_cache_) return std::nullopt;
    }
    std::optional<T> out(std::move(slots_[tail & mask_]));
    slots_[tail & mask_] =
        T{};  // drop our copy now (a frame handle returns its buffer later otherwise)
    tail_.store(tail + 1, std::memory_order_release);
    return out;
  }
  // Consumer, blocking: the next item, or nothing once closed and drained.
  std::optional<T> pop() {
    for (;;) {
      // Read the signal before looking, so a push between the look and the wait wakes us.
      const uint32_t seen = signal_.load(std::memory_order_acquire);
      if (auto item = tryPop()) return item;
      if (closed_.load(std::memory_order_acquire)) {
        if (auto item = tryPop()) return item;
        return std::nullopt;
      }
      signal_.wait(seen, std::memory_order_acquire);
    }
  }
  // Approximate, for statistics.
  std::size_t size() const {
    return std::size_t(head_.load(std::memory_order_acquire) -
                       tail_.load(std::memory_order_acquire));
  }

 private:
  static constexpr std::size_t kLine = 64;
  std::vector<T> slots_;
  std::size_t mask_ = 0;
  alignas(kLine) std::atomic<uint64_t> head_{0};  // written by the producer
  uint64_t tail_cache_ = 0;                       // producer's last view of tail_
  alignas(kLine) std::atomic<uint64_t> tail_{0};  // written by the consumer
  uint64_t head_cache_ = 0;                       // consumer's last view of head_
  alignas(kLine) std::atomic<bool> closed_{false};
  std::atomic<uint32_t> signal_{0};  // bumped by every push and by close(): what pop() waits on
};

}  // namespace fringe
