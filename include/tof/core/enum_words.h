#pragma once
// The words that name an enum's values in files (a scene's keys, meta.json), in the enum's
// order: EnumWords<E>::names, specialised beside each enum. Readers and writers use these and
// nothing else, so that no code compares such a value as a string.
#include <cstddef>

namespace tof {

template <class E>
struct EnumWords;

template <class E>
const char* word_of(E value) {
  return EnumWords<E>::names[size_t(value)];
}

}  // namespace tof
