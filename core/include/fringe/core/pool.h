// A fixed set of objects allocated once and lent out, for the buffers of the 60 fps loop.
//
// Ownership: the ObjectPool owns every object for its whole life; it must outlive every handle
// taken from it (checked in debug builds). acquire() lends one object as a PoolHandle, which is
// move-only and gives the object back when dropped. A PoolHandle can become a SharedRef
// (copyable, reference-counted) when several consumers need the same object, e.g. one camera
// frame in three sliding windows; the object goes back when the last reference drops. Neither
// allocates: the count lives in the pool's slot.
//
// Threading: acquire() and the return of an object are safe from any thread (a short mutex,
// never held while user code runs). The object itself belongs to whoever holds the handle; a
// SharedRef gives const access only, so shared objects are read-only.
#pragma once

#include <atomic>
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

namespace fringe {

template <typename T>
class ObjectPool;

template <typename T>
class SharedRef;

template <typename T>
class PoolHandle {
 public:
  PoolHandle() = default;
  PoolHandle(const PoolHandle&) = delete;
  PoolHandle& operator=(const PoolHandle&) = delete;
  PoolHandle(PoolHandle&& other) noexcept
      : pool_(std::exchange(other.pool_, nullptr)), index_(other.index_) {}
  PoolHandle& operator=(PoolHandle&& other) noexcept {
    if (this != &other) {
      reset();
      pool_ = std::exchange(other.pool_, nullptr);
      index_ = other.index_;
    }
    return *this;
  }
  ~PoolHandle() { reset(); }

  explicit operator bool() const { return pool_ != nullptr; }
  T& operator*() const { return pool_->object(index_); }
  T* operator->() const { return &pool_->object(index_); }
  // Gives the object back now.
  void reset();
  // Turns this handle into the first shared reference.
  SharedRef<T> share() &&;

 private:
  friend class ObjectPool<T>;
  PoolHandle(ObjectPool<T>* pool, uint32_t index) : pool_(pool), index_(index) {}
  ObjectPool<T>* pool_ = nullptr;
  uint32_t index_ = 0;
};

template <typename T>
class SharedRef {
 public:
  SharedRef() = default;
  SharedRef(const SharedRef& other) : pool_(other.pool_), index_(other.index_) {
    if (pool_) pool_->addRef(index_);
  }
  SharedRef& operator=(const SharedRef& other) {
    if (this != &other) {
      reset();
      pool_ = other.pool_;
      index_ = other.index_;
      if (pool_) pool_->addRef(index_);
    }
    return *this;
  }
  SharedRef(SharedRef&& other) noexcept
      : pool_(std::exchange(other.pool_, nullptr)), index_(other.index_) {}
  SharedRef& operator=(SharedRef&& other) noexcept {
    if (this != &other) {
      reset();
      pool_ = std::exchange(other.pool_, nullptr);
      index_ = other.index_;
    }
    return *this;
  }
  ~SharedRef() { reset(); }

  explicit operator bool() const { return pool_ != nullptr; }
  const T& operator*() const { return pool_->object(index_); }
  const T* operator->() const { return &pool_->object(index_); }
  void reset() {
    if (pool_) pool_->release(index_);
    pool_ = nullptr;
  }

 private:
  friend class PoolHandle<T>;
  SharedRef(ObjectPool<T>* pool, uint32_t index) : pool_(pool), index_(index) {}
  ObjectPool<T>* pool_ = nullptr;
  uint32_t index_ = 0;
};

template <typename T>
class ObjectPool {
 public:
  // Makes `count` objects with `make(i)` now; nothing is allocated afterwards.
  ObjectPool(std::size_t count, const std::function<T(std::size_t)>& make)
      : slots_(count), free_(count) {
    for (std::size_t i = 0; i < count; ++i) {
      slots_[i].object = make(i);
      free_[i] = uint32_t(count - 1 - i);
    }
  }
  ObjectPool(const ObjectPool&) = delete;
  ObjectPool& operator=(const ObjectPool&) = delete;
  ~ObjectPool() { assert(available() == slots_.size() && "an object outlived its pool"); }

  // Lends a free object, or nothing when every object is out (the caller counts that).
  std::optional<PoolHandle<T>> acquire() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (free_.empty()) return std::nullopt;
    const uint32_t index = free_.back();
    free_.pop_back();
    slots_[index].refs.store(1, std::memory_order_relaxed);
    return PoolHandle<T>(this, index);
  }
  std::size_t size() const { return slots_.size(); }
  std::size_t available() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return free_.size();
  }
  // Every object, for set-up and inspection while none is lent out.
  T& objectAt(std::size_t i) { return slots_[i].object; }

 private:
  friend class PoolHandle<T>;
  friend class SharedRef<T>;
  struct Slot {
    T object{};
    std::atomic<int> refs{0};
  };
  T& object(uint32_t index) { return slots_[index].object; }
  void addRef(uint32_t index) { slots_[index].refs.fetch_add(1, std::memory_order_relaxed); }
  void release(uint32_t index) {
    // acq_rel: the last holder's writes to the object happen before its next borrower's.
    if (slots_[index].refs.fetch_sub(1, std::memory_order_acq_rel) != 1) return;
    std::lock_guard<std::mutex> lock(mutex_);
    free_.push_back(index);  // capacity reserved for every slot: never allocates
  }

  std::vector<Slot> slots_;
  std::vector<uint32_t> free_;
  mutable std::mutex mutex_;
};

template <typename T>
void PoolHandle<T>::reset() {
  if (pool_) pool_->release(index_);
  pool_ = nullptr;
}

template <typename T>
SharedRef<T> PoolHandle<T>::share() && {
  return SharedRef<T>(std::exchange(pool_, nullptr), index_);
}

}  // namespace fringe
