#pragma once
// The lock that makes one process the owner of a run directory: `run`, `resume` and `repair` take
// it before they read or write anything of the run, and hold it until they exit
// (docs/reliability.md). An advisory lock (flock) on DIR/run.lock, which holds the owner's pid; the
// kernel releases it when the owner exits however it ends, so a lock file left behind by a killed
// run is no obstacle.
#include <filesystem>
#include <string>

namespace shearcell {

class RunLock {
 public:
  // Takes the lock of `dir` for `command` (run, resume, repair), or throws InputError naming the
  // holder's pid when another process has it. `create`: make `dir` if it is missing (run); else a
  // missing directory is a FileError.
  RunLock(const std::filesystem::path& dir, const std::string& command, bool create);
  ~RunLock();
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;

  // Whether this lock made the directory (a run that fails before its first checkpoint removes
  // only what it made).
  bool made_dir() const { return made_dir_; }
  // Unlocks and removes the lock file, and the directory if this lock made it and it is empty.
  void release_and_remove();

  static std::filesystem::path file_of(const std::filesystem::path& dir) { return dir / "run.lock"; }
  // Whether a live process holds the lock of `dir`: its pid (-1 if it has not written it yet), or
  // 0 (shearcell verify; a lock file nobody holds is not a running run).
  static long holder(const std::filesystem::path& dir);

 private:
  std::filesystem::path dir_;
  int fd_ = -1;
  bool made_dir_ = false;
};

}  // namespace shearcell
