#pragma once
// Shared by the libFuzzer targets: a per-process scratch file for readers that take a path, and the
// rule every target enforces: a reader may only fail with the project's own one-line errors.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <typeinfo>

namespace shearcell::fuzz {

// A directory of this process's own under /dev/shm (or TMPDIR when /dev/shm is missing), removed
// at exit: HDF5 readers take a path, so every input is written to a file first.
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    std::filesystem::path base = std::filesystem::exists("/dev/shm") ? "/dev/shm" : std::filesystem::temp_directory_path();
    std::filesystem::path d = base / ("shearcell-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    static const std::string keep = d.string();
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(keep, ec);
    });
    return d;
  }();
  return dir;
}

inline void write_bytes(const std::filesystem::path& path, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) {
    std::fprintf(stderr, "fuzz: cannot write %s\n", path.c_str());
    std::abort();
  }
}

// Any exception other than the expected ones is a finding: print it and abort, so that libFuzzer
// records the input as a crash.
[[noreturn]] inline void unexpected(const char* target, const std::exception* e) {
  std::fprintf(stderr, "%s: unexpected exception %s: %s\n", target, e ? typeid(*e).name() : "(not std::exception)",
               e ? e->what() : "");
  std::abort();
}

}  // namespace shearcell::fuzz
