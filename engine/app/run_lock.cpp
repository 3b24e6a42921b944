#include "engine/app/run_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <string>
#include <system_error>

#include "core/error.hpp"

namespace fs = std::filesystem;

namespace shearcell {

namespace {

// What the lock file says of its holder: "pid command\n".
long read_pid(int fd) {
  char buf[64] = {};
  const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
  return n > 0 ? std::strtol(buf, nullptr, 10) : 0;
}

bool same_file(int fd, const fs::path& path) {
  struct stat a {}, b {};
  return ::fstat(fd, &a) == 0 && ::stat(path.c_str(), &b) == 0 && a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}

}  // namespace

RunLock::RunLock(const fs::path& dir, const std::string& command, bool create) : dir_(dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) {
    if (!create) throw FileError(dir.string() + ": no such run directory");
    made_dir_ = fs::create_directories(dir, ec);
    if (ec) throw FileError("cannot create the run directory " + dir.string() + ": " + ec.message());
  } else if (!fs::is_directory(dir, ec)) {
    throw FileError(dir.string() + ": not a directory");
  }
  const fs::path file = file_of(dir);
  // A lock file that its holder removes between our open and our lock is not the lock any more:
  // take the lock of the file that is there.
  for (int attempt = 0; attempt < 100; ++attempt) {
    const int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) {
      const int err = errno;
      if (made_dir_) fs::remove(dir, ec);
      throw FileError(file.string() + ": cannot create the run's lock file (" + std::strerror(err) + ")");
    }
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      if (err != EWOULDBLOCK && err != ENOSYS) {
        ::close(fd);
        throw FileError(file.string() + ": cannot lock (" + std::strerror(err) + ")");
      }
      if (err == EWOULDBLOCK) {
        const long pid = read_pid(fd);
        ::close(fd);
        throw InputError(dir.string() + " is in use by another shearcell process" +
                         (pid > 0 ? " (pid " + std::to_string(pid) + ")" : std::string()) +
                         ": not started (wait for it to end, or stop it with kill -TERM)");
      }
    }
    if (!same_file(fd, file)) {
      ::close(fd);
      continue;
    }
    fd_ = fd;
    const std::string who = std::to_string(::getpid()) + " " + command + "\n";
    if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, who.data(), who.size(), 0) != static_cast<ssize_t>(who.size())) {
      // The lock holds without the note; only the message of a refused second process is poorer.
    }
    return;
  }
  throw FileError(file.string() + ": cannot lock (the lock file keeps being replaced)");
}

RunLock::~RunLock() {
  if (fd_ >= 0) ::close(fd_);
}

void RunLock::release_and_remove() {
  if (fd_ < 0) return;
  std::error_code ec;
  // Removed while still locked: a process that opened it meanwhile finds it replaced (same_file).
  fs::remove(file_of(dir_), ec);
  ::close(fd_);
  fd_ = -1;
  if (made_dir_ && fs::is_empty(dir_, ec)) fs::remove(dir_, ec);
}

long RunLock::holder(const fs::path& dir) {
  const int fd = ::open(file_of(dir).c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return 0;
  long pid = 0;
  if (::flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK) {
    pid = read_pid(fd);
    if (pid <= 0) pid = -1;  // held, by a process that has not written its pid yet
  }
  ::close(fd);
  return pid;
}

}  // namespace shearcell
