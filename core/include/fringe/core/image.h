// Image planes: a non-owning strided view and an owning, 64-byte aligned buffer.
//
// Ownership: Image<T> owns its pixels and is move-only; ImageView<T> borrows them for as long as
// the Image (or foreign buffer) it points into lives. Strides are in elements, not bytes.
#pragma once

#include <cassert>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>
#include <type_traits>

namespace fringe {

template <typename T>
class ImageView {
 public:
  ImageView() = default;
  ImageView(T* data, int width, int height, std::ptrdiff_t stride)
      : data_(data), width_(width), height_(height), stride_(stride) {}
  ImageView(T* data, int width, int height) : ImageView(data, width, height, width) {}

  // A view of mutable pixels converts to a view of const pixels.
  template <typename U, typename = std::enable_if_t<std::is_same_v<const U, T>>>
  ImageView(const ImageView<U>& other)  // NOLINT(google-explicit-constructor)
      : data_(other.data()), width_(other.width()), height_(other.height()),
        stride_(other.stride()) {}

  T* data() const { return data_; }
  int width() const { return width_; }
  int height() const { return height_; }
  std::ptrdiff_t stride() const { return stride_; }
  std::size_t pixelCount() const { return std::size_t(width_) * std::size_t(height_); }
  bool empty() const { return data_ == nullptr || width_ <= 0 || height_ <= 0; }
  bool contiguous() const { return stride_ == width_; }

  T* row(int y) const {
    assert(y >= 0 && y < height_);
    return data_ + std::ptrdiff_t(y) * stride_;
  }
  T& at(int x, int y) const {
    assert(x >= 0 && x < width_);
    return row(y)[x];
  }

 private:
  T* data_ = nullptr;
  int width_ = 0;
  int height_ = 0;
  std::ptrdiff_t stride_ = 0;
};

// The rows [first, last) of a view, as a view (a band of an image pass split across threads).
template <typename T>
ImageView<T> rowsOf(const ImageView<T>& view, int first, int last) {
  assert(first >= 0 && first <= last && last <= view.height());
  return ImageView<T>(view.data() + std::ptrdiff_t(first) * view.stride(), view.width(), last - first, view.stride());
}

// Owning image with rows packed (stride == width) in one 64-byte aligned allocation, so SIMD
// kernels may use aligned loads at row 0 and whole-image loops may treat it as one array.
template <typename T>
class Image {
  static_assert(std::is_trivially_copyable_v<T>, "Image holds plain pixel types");

 public:
  Image() = default;
  Image(int width, int height) { reset(width, height); }
  Image(const Image&) = delete;
  Image& operator=(const Image&) = delete;
  Image(Image&& other) noexcept { *this = std::move(other); }
  Image& operator=(Image&& other) noexcept {
    pixels_ = std::move(other.pixels_);
    width_ = other.width_;
    height_ = other.height_;
    capacity_ = other.capacity_;
    other.width_ = other.height_ = 0;
    other.capacity_ = 0;
    return *this;
  }

  // Resizes; reuses the allocation when it is large enough, so a decoder that sees the same
  // frame size every call allocates once. Contents are unspecified afterwards.
  // A new allocation is written through once (zeros) here: the kernel maps its pages now, when
  // pools and decoders are set up, and not in the first frames that write them — measured on
  // a 1280x1024 live decode, faulting in ~400 MB of pool and decoder buffers made the first
  // windows 60-130 ms late.
  void reset(int width, int height) {
    assert(width >= 0 && height >= 0);
    const std::size_t count = std::size_t(width) * std::size_t(height);
    if (count > capacity_) {
      const std::size_t bytes = ((count * sizeof(T) + 63) / 64) * 64;
      pixels_.reset(static_cast<T*>(::operator new[](bytes, std::align_val_t{64})));
      std::memset(static_cast<void*>(pixels_.get()), 0, bytes);
      capacity_ = count;
    }
    width_ = width;
    height_ = height;
  }
  void fill(const T& value) {
    T* p = data();
    for (std::size_t i = 0, n = pixelCount(); i < n; ++i) p[i] = value;
  }

  T* data() { return pixels_.get(); }
  const T* data() const { return pixels_.get(); }
  int width() const { return width_; }
  int height() const { return height_; }
  std::size_t pixelCount() const { return std::size_t(width_) * std::size_t(height_); }
  bool empty() const { return pixelCount() == 0; }
  T* row(int y) { return data() + std::ptrdiff_t(y) * width_; }
  const T* row(int y) const { return data() + std::ptrdiff_t(y) * width_; }
  T& at(int x, int y) { return row(y)[x]; }
  const T& at(int x, int y) const { return row(y)[x]; }

  ImageView<T> view() { return {data(), width_, height_, width_}; }
  ImageView<const T> view() const { return {data(), width_, height_, width_}; }
  ImageView<const T> cview() const { return view(); }

 private:
  struct AlignedDelete {
    void operator()(T* p) const { ::operator delete[](p, std::align_val_t{64}); }
  };
  std::unique_ptr<T, AlignedDelete> pixels_;
  int width_ = 0;
  int height_ = 0;
  std::size_t capacity_ = 0;
};

}  // namespace fringe
