// A bounded multi-producer / multi-consumer queue whose behaviour when full is chosen, and
// stated, by whoever creates it:
//   kBlock        push() waits for room: offline processing, where nothing may be lost.
//   kDropOldest   push() always succeeds; when full the oldest item is discarded and counted:
//                 live sinks that must never hold up the stage before them.
//   kLatestOnly   kDropOldest with room for one: a slot that always holds the newest item
//                 (live preview).
// pop() blocks until an item arrives or the queue is closed and drained. Storage is allocated
// once, in the constructor; push and pop never allocate. Dropped items are destroyed outside
// the lock (a pooled handle returns its buffer then).
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

namespace fringe {

enum class QueuePolicy { kBlock, kDropOldest, kLatestOnly };

template <typename T>
class BoundedQueue {
 public:
  BoundedQueue(std::size_t capacity, QueuePolicy policy)
      : slots_(policy == QueuePolicy::kLatestOnly ? 1 : (capacity == 0 ? 1 : capacity)),
        policy_(policy) {}
  BoundedQueue(const BoundedQueue&) = delete;
  BoundedQueue& operator=(const BoundedQueue&) = delete;

  QueuePolicy policy() const { return policy_; }
  std::size_t capacity() const { return slots_.size(); }

  // Returns false only when the queue is closed (the item is then dropped by the caller).
  // With `discarded_out`, an item dropped to make room is handed to the caller (to see what
  // was lost) instead of being destroyed here.
  bool push(T item, std::optional<T>* discarded_out = nullptr) {
    std::optional<T> discarded_here;
    std::optional<T>& discarded = discarded_out ? *discarded_out : discarded_here;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      if (policy_ == QueuePolicy::kBlock) {
        not_full_.wait(lock, [&] { return closed_ || count_ < slots_.size(); });
      }
      if (closed_) return false;
      if (count_ == slots_.size()) {
        discarded.emplace(std::move(slots_[head_]));
        head_ = (head_ + 1) % slots_.size();
        --count_;
        ++dropped_;
      }
      slots_[(head_ + count_) % slots_.size()] = std::move(item);
      ++count_;
      ++pushed_;
    }
    not_empty_.notify_one();
    return true;
  }

  // The oldest item; nothing once closed and empty.
  std::optional<T> pop() {
    std::unique_lock<std::mutex> lock(mutex_);
    not_empty_.wait(lock, [&] { return closed_ || count_ > 0; });
    return take(lock);
  }
  // As pop(), but gives up after `timeout` (returns nothing then, too).
  template <typename Rep, typename Period>
  std::optional<T> popFor(std::chrono::duration<Rep, Period> timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!not_empty_.wait_for(lock, timeout, [&] { return closed_ || count_ > 0; }))
      return std::nullopt;
    return take(lock);
  }

  // No more pushes; consumers drain what is queued. Blocked producers return false.
  void close() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      closed_ = true;
    }
    not_empty_.notify_all();
    not_full_.notify_all();
  }

  std::size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return count_;
  }
  uint64_t dropped() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
  }
  uint64_t pushed() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return pushed_;
  }

 private:
  // Removes the oldest item under `lock` (held), then releases the lock and wakes a producer.
  std::optional<T> take(std::unique_lock<std::mutex>& lock) {
    if (count_ == 0) return std::nullopt;
    std::optional<T> out(std::move(slots_[head_]));
    slots_[head_] = T{};
    head_ = (head_ + 1) % slots_.size();
    --count_;
    lock.unlock();
    not_full_.notify_one();
    return out;
  }

  std::vector<T> slots_;
  const QueuePolicy policy_;
  std::size_t head_ = 0, count_ = 0;
  uint64_t dropped_ = 0, pushed_ = 0;
  bool closed_ = false;
  mutable std::mutex mutex_;
  std::condition_variable not_empty_, not_full_;
};

}  // namespace fringe
