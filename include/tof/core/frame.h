#pragma once
// A frame: named, typed, planar image channels (row 0 at the top), as the renderer and the
// sensor stages produce them and the exporters write them.
#include <cstddef>
#include <cstring>
#include <cstdint>
#include <new>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "tof/core/channel_id.h"
#include "tof/core/dtype.h"
#include "tof/core/name_map.h"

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

struct Channel {
  DType dtype = DType::f32;
  int width = 0, height = 0;
  int components = 1;  // 1, or 3 for vectors stored (H, W, 3)
  FrameVector<std::byte> bytes;

  Channel() = default;
  // Zeroed.
  Channel(DType type, int w, int h, int c = 1) : Channel(type, w, h, c, Unfilled{}) {
    if (!bytes.empty()) std::memset(bytes.data(), 0, bytes.size());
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
  NameMap<Channel> channels;  // in name order

  // A zeroed channel (replacing one of the same name).
  Channel& add(const std::string& name, DType type, int w, int h, int components = 1) {
    return channels[name] = Channel(type, w, h, components);
  }
  // A channel whose caller sets every element before anything reads it: not zeroed.
  Channel& add_to_fill(const std::string& name, DType type, int w, int h, int components = 1) {
    return channels[name] = Channel(type, w, h, components, Channel::Unfilled{});
  }

  // The same by typed id (channel_id.h): the id brings the element type and components (the
  // transient's components, its bins, are given); the elements come back.
  template <class T, int C>
  T* add(ChannelId<T, C> id, int w, int h, int components = C) {
    return (channels[id.name] = Channel(id.dtype, w, h, checked(components))).template data<T>();
  }
  template <class T, int C>
  T* add_to_fill(ChannelId<T, C> id, int w, int h, int components = C) {
    return (channels[id.name] = Channel(id.dtype, w, h, checked(components), Channel::Unfilled{})).template data<T>();
  }
  template <class T>
  T* add(IndexedChannelId<T> id, size_t index, int w, int h) {
    return (channels[id.name(index)] = Channel(id.dtype, w, h)).template data<T>();
  }
  template <class T>
  T* add_to_fill(IndexedChannelId<T> id, size_t index, int w, int h) {
    return (channels[id.name(index)] = Channel(id.dtype, w, h, 1, Channel::Unfilled{})).template data<T>();
  }

  // A channel by typed id: `at` throws std::out_of_range naming a missing channel, `find` gives
  // nullptr; both throw std::logic_error where the channel has another element type.
  template <class T, int C>
  T* find(ChannelId<T, C> id) {
    auto it = channels.find(id.name);
    return it == channels.end() ? nullptr : it->second.template data<T>();
  }
  template <class T, int C>
  const T* find(ChannelId<T, C> id) const {
    auto it = channels.find(id.name);
    return it == channels.end() ? nullptr : it->second.template data<T>();
  }
  template <class T, int C>
  T* at(ChannelId<T, C> id) {
    return at_name(id.name).template data<T>();
  }
  template <class T, int C>
  const T* at(ChannelId<T, C> id) const {
    return at_name(id.name).template data<T>();
  }
  template <class T>
  T* at(IndexedChannelId<T> id, size_t index) {
    return at_name(id.name(index)).template data<T>();
  }
  template <class T>
  const T* at(IndexedChannelId<T> id, size_t index) const {
    return at_name(id.name(index)).template data<T>();
  }
  bool has(const std::string& name) const { return channels.count(name) != 0; }
  template <class T, int C>
  bool has(ChannelId<T, C> id) const {
    return channels.count(id.name) != 0;
  }

 private:
  static int checked(int components) {
    if (components < 1) throw std::logic_error("a channel needs at least one component (the transient: its bins)");
    return components;
  }
  const Channel& at_name(const std::string& name) const {
    auto it = channels.find(name);
    if (it == channels.end()) throw std::out_of_range("the frame has no channel '" + name + "'");
    return it->second;
  }
  Channel& at_name(const std::string& name) { return const_cast<Channel&>(std::as_const(*this).at_name(name)); }
};

}  // namespace tof
