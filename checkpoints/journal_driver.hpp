#pragma once
// The file driver under every file the HDF5 wrapper (h5.hpp) opens: POSIX I/O that never
// overwrites, outside a flush journal FILE.journal, a byte the file's last completed flush may
// reference, so a writer killed at any moment leaves a file that opens as of a flush; and the
// commit lock that lets readers see one flush of a file another process goes on writing
// (docs/checkpoints.md).
#include <hdf5.h>

#include <string>

namespace shearcell::h5::journal {

// The driver's HDF5 identifier (registered on first use).
hid_t driver();

// While one is alive, files the driver opens are salvaged (File::open_salvage): a file cut short
// at its end opens, and reads past its real end fail instead of returning zeros.
class SalvageOpen {
 public:
  SalvageOpen();
  ~SalvageOpen();
  SalvageOpen(const SalvageOpen&) = delete;
  SalvageOpen& operator=(const SalvageOpen&) = delete;
};

// The commit lock of a file's writer: held shared while a reader opens, exclusive while the writer
// commits a flush into bytes a reader may already rely on. An open-file-description lock on one
// byte at 2^62, independent of the flock that keeps writers apart.
class CommitLock {
 public:
  // Waits up to max_wait seconds for the lock (shared: F_RDLCK, exclusive: F_WRLCK) on `fd`.
  CommitLock(int fd, short type, double max_wait);
  // The same on a descriptor of its own for `path` (readers).
  CommitLock(const std::string& path, short type, double max_wait);
  ~CommitLock();
  CommitLock(const CommitLock&) = delete;
  CommitLock& operator=(const CommitLock&) = delete;

 private:
  void acquire(short type, double max_wait);
  int fd_ = -1;
  bool own_fd_ = false;
  bool held_ = false;
};

// How long a reader waits for a flush to be committed, and a writer for readers to finish
// opening, before going on without the lock (a stopped process must not stall the other for ever).
inline constexpr double kReaderWait = 60.0;
inline constexpr double kWriterWait = 60.0;

// FILE.journal, and whether one is complete (its flush is then finished by the next writer and
// read through by readers).
std::string journal_path(const std::string& file);
bool journal_complete(const std::string& journal);

}  // namespace shearcell::h5::journal
