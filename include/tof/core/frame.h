#pragma once
// A frame: named, typed, planar image channels (row 0 at the top), as the renderer and the
// sensor stages produce them and the exporters write them.
#include <cstddef>
#include <algorithm>
#include <cstdint>
#include <map>
#include <new>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

// TBB's scalable allocator (libtbbmalloc), its C interface only: <tbb/scalable_allocator.h>
// would bring some 100,000 lines into every file that sees a frame, plugins included.
extern "C" void* scalable_malloc(size_t size);
extern "C" void scalable_free(void* ptr);

namespace tof {

// Frame buffers come from TBB's scalable allocator, which keeps freed memory for the next
// frame: with the system allocator every frame's megabytes were handed back to the kernel
// and faulted in again (a third of the sensor stages' time on this VM).
template <class T>
struct ScalableAllocator {
  using value_type = T;
  ScalableAllocator() = default;
  template <class U>
  ScalableAllocator(const ScalableAllocator<U>&) noexcept {}
  T* allocate(size_t n) {
    if (void* p = scalable_malloc(n * sizeof(T))) return static_cast<T*>(p);
    throw std::bad_alloc();
  }
  void deallocate(T* p, size_t) noexcept { scalable_free(p); }
  // Elements are default-initialised (plain bytes and numbers: left as they are): a channel
  // says itself whether it starts zeroed (Channel's constructors).
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  template <class U>
  bool operator==(const ScalableAllocator<U>&) const noexcept {
    return true;
  }
};

#ifdef TOF_SYSTEM_ALLOCATOR
// ThreadSanitizer builds: memory that tbbmalloc recycles between threads looks like a race to
// a sanitizer that cannot see inside it.
template <class T>
using FrameVector = std::vector<T>;
#else
template <class T>
using FrameVector = std::vector<T, ScalableAllocator<T> >;
#endif

enum class DType : uint8_t { f32, i32, u8 };

constexpr size_t dtype_size(DType t) { return t == DType::u8 ? 1 : 4; }
template <class T>
constexpr DType dtype_of();
template <>
constexpr DType dtype_of<float>() {
  return DType::f32;
}
template <>
constexpr DType dtype_of<int32_t>() {
  return DType::i32;
}
template <>
constexpr DType dtype_of<uint8_t>() {
  return DType::u8;
}

struct Channel {
  DType dtype = DType::f32;
  int width = 0, height = 0;
  int components = 1;  // 1, or 3 for vectors stored (H, W, 3)
  FrameVector<std::byte> bytes;

  Channel() = default;
  // Zeroed.
  Channel(DType type, int w, int h, int c = 1) : Channel(type, w, h, c, Unfilled{}) {
    std::fill(bytes.begin(), bytes.end(), std::byte{0});
  }
  // Not zeroed, for a channel whose writer sets every element before anything reads it (the
  // zeroing was a pass over every byte of every frame).
  struct Unfilled {};
  Channel(DType type, int w, int h, int c, Unfilled)
      : dtype(type), width(w), height(h), components(c), bytes(size_t(w) * h * c * dtype_size(type)) {}

  size_t element_count() const { return size_t(width) * height * components; }

  template <class T>
  T* data() {
    check<T>();
    return reinterpret_cast<T*>(bytes.data());
  }
  template <class T>
  const T* data() const {
    check<T>();
    return reinterpret_cast<const T*>(bytes.data());
  }

 private:
  template <class T>
  void check() const {
    if (dtype_of<T>() != dtype) throw std::logic_error("channel accessed with the wrong element type");
  }
};

struct Frame {
  int index = 0;
  std::map<std::string, Channel> channels;

  // A zeroed channel (replacing one of the same name).
  Channel& add(const std::string& name, DType type, int w, int h, int components = 1) {
    return channels[name] = Channel(type, w, h, components);
  }
  // A channel whose caller sets every element before anything reads it: not zeroed.
  Channel& add_to_fill(const std::string& name, DType type, int w, int h, int components = 1) {
    return channels[name] = Channel(type, w, h, components, Channel::Unfilled{});
  }
};

}  // namespace tof
