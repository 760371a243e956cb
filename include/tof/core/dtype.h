#pragma once
// The element types of a frame's channels, and the C++ type of each.
#include <cstddef>
#include <cstdint>

namespace tof {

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

}  // namespace tof
