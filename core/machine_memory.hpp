#pragma once
// How much memory this process may use: the machine's (MemTotal of /proc/meminfo) and, where
// lower, its control group's limit (cgroup v2 memory.max of its group and the groups above it,
// cgroup v1 memory.limit_in_bytes) or its address-space limit (RLIMIT_AS, `ulimit -v`).
#include <cstdint>
#include <string>

namespace shearcell {

struct MemoryLimit {
  std::uint64_t bytes = 0;      // the lowest of the limits found; 0 if none could be read
  std::uint64_t mem_total = 0;  // MemTotal, 0 if unknown
  std::string what;             // the limits found, for messages: "MemTotal 23.5 GiB, cgroup memory.max 8 GiB"
};

MemoryLimit memory_limit();

// 23.5 GiB, 512 MiB, 80 KiB.
std::string format_bytes(double bytes);

}  // namespace shearcell
