#pragma once
// 64-bit FNV-1a, the checksum of the checkpoints, the chunk map and the journal
// (docs/checkpoints.md): fnv1a(h, bytes) continues a hash h over more bytes.
#include <cstddef>
#include <cstdint>

namespace shearcell {

inline constexpr std::uint64_t fnv1a_seed = 0xcbf29ce484222325ULL;

inline std::uint64_t fnv1a(std::uint64_t h, const void* p, std::size_t n) {
  const auto* b = static_cast<const unsigned char*>(p);
  for (std::size_t i = 0; i < n; ++i) {
    h ^= b[i];
    h *= 0x100000001b3ULL;
  }
  return h;
}

}  // namespace shearcell
