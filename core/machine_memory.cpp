#include "core/machine_memory.hpp"

#include <sys/resource.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

namespace shearcell {

namespace {

namespace fs = std::filesystem;

// A limit file's number; nothing for "max", a value meaning "unlimited" (cgroup v1 writes
// 2^63 rounded down to a page), or a file that is not there.
std::optional<std::uint64_t> read_limit(const fs::path& file) {
  std::ifstream in(file);
  std::string text;
  if (!(in >> text) || text == "max") return std::nullopt;
  std::uint64_t x = 0;
  std::istringstream parse(text);
  if (!(parse >> x) || x >= (std::uint64_t{1} << 62)) return std::nullopt;
  return x;
}

std::optional<std::uint64_t> lower(std::optional<std::uint64_t> a, std::optional<std::uint64_t> b) {
  if (!a) return b;
  if (!b) return a;
  return std::min(*a, *b);
}

// The lowest memory limit of this process's control groups. A group's path in /proc/self/cgroup
// is relative to the hierarchy's root, which a container mounts at /sys/fs/cgroup[/memory]: the
// group's own directory may then not exist there, and the mount's root holds the container's
// limit.
std::optional<std::uint64_t> cgroup_limit() {
  std::ifstream in("/proc/self/cgroup");
  std::optional<std::uint64_t> limit;
  std::string line;
  while (std::getline(in, line)) {
    const auto first = line.find(':'), second = line.find(':', first + 1);
    if (first == std::string::npos || second == std::string::npos) continue;
    const std::string controllers = line.substr(first + 1, second - first - 1);
    const fs::path group = fs::path(line.substr(second + 1)).relative_path();
    fs::path root, file;
    if (controllers.empty()) {
      root = "/sys/fs/cgroup";
      file = "memory.max";
    } else if (("," + controllers + ",").find(",memory,") != std::string::npos) {
      root = "/sys/fs/cgroup/memory";
      file = "memory.limit_in_bytes";
    } else {
      continue;
    }
    for (fs::path p = group;; p = p.parent_path()) {
      limit = lower(limit, read_limit(root / p / file));
      if (p.empty()) break;
    }
  }
  return limit;
}

}  // namespace

std::string format_bytes(double bytes) {
  const char* unit[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  int k = 0;
  while (bytes >= 1024.0 && k < 6) bytes /= 1024.0, ++k;
  char buf[48];
  std::snprintf(buf, sizeof buf, bytes < 10.0 && k > 0 ? "%.1f %s" : "%.0f %s", bytes, unit[k]);
  return buf;
}

MemoryLimit memory_limit() {
  MemoryLimit m;
  std::ifstream in("/proc/meminfo");
  std::string key;
  std::uint64_t kib = 0;
  while (in >> key >> kib) {
    if (key == "MemTotal:") {
      m.mem_total = kib * 1024;
      break;
    }
    in.ignore(1 << 10, '\n');
  }
  std::optional<std::uint64_t> limit;
  if (m.mem_total > 0) {
    limit = m.mem_total;
    m.what = "MemTotal " + format_bytes(static_cast<double>(m.mem_total));
  }
  const auto add = [&](const char* name, std::optional<std::uint64_t> x) {
    if (!x) return;
    m.what += (m.what.empty() ? "" : ", ") + std::string(name) + " " + format_bytes(static_cast<double>(*x));
    limit = lower(limit, x);
  };
  add("cgroup memory limit", cgroup_limit());
  rlimit as{};
  if (getrlimit(RLIMIT_AS, &as) == 0 && as.rlim_cur != RLIM_INFINITY)
    add("address-space limit (ulimit -v)", static_cast<std::uint64_t>(as.rlim_cur));
  m.bytes = limit.value_or(0);
  return m;
}

}  // namespace shearcell
