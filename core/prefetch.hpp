#pragma once
// Prefetch hints for an object of up to two cache lines: the lines of its first and last bytes
// (one request when they are the same line). Only a hint: nothing is read.
#include <cstddef>

namespace shearcell {

inline void prefetch_object(const void* p, std::size_t bytes) {
  const char* c = static_cast<const char*>(p);
  __builtin_prefetch(c);
  __builtin_prefetch(c + bytes - 1);
}

}  // namespace shearcell
