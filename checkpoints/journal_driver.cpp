// The journaling file driver and the commit lock (docs/checkpoints.md, "The run file survives a
// kill" and "Readers of a live run").
#include "checkpoints/journal_driver.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <thread>
#include <vector>

#include "checkpoints/h5.hpp"
#include "core/fnv.hpp"

namespace shearcell::h5::journal {

std::string journal_path(const std::string& file) { return file + ".journal"; }

// An open file description's lock on one byte far past any data (Linux OFD locks: released when
// the description is closed, whichever process or thread holds it, and independent of the flock
// that keeps writers apart).
constexpr off_t kCommitLockByte = off_t{1} << 62;

CommitLock::CommitLock(int fd, short type, double max_wait) : fd_(fd) { acquire(type, max_wait); }

CommitLock::CommitLock(const std::string& path, short type, double max_wait)
    : fd_(::open(path.c_str(), O_RDONLY | O_CLOEXEC)), own_fd_(true) {
  if (fd_ >= 0) acquire(type, max_wait);
}

void CommitLock::acquire(short type, double max_wait) {
  struct flock lk {};
  lk.l_type = type;
  lk.l_whence = SEEK_SET;
  lk.l_start = kCommitLockByte;
  lk.l_len = 1;
  // Poll rather than block: after max_wait (a stopped process holding the lock) go on without it.
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0;; ++k) {
    if (::fcntl(fd_, F_OFD_SETLK, &lk) == 0) {
      held_ = true;
      return;
    }
    if (errno != EAGAIN && errno != EACCES && errno != EINTR) return;  // no OFD locks here (ENOLCK, EINVAL)
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > max_wait) return;
    std::this_thread::sleep_for(std::chrono::microseconds(k < 100 ? 100 : 2000));
  }
}

CommitLock::~CommitLock() {
  if (held_) {
    struct flock lk {};
    lk.l_type = F_UNLCK;
    lk.l_whence = SEEK_SET;
    lk.l_start = kCommitLockByte;
    lk.l_len = 1;
    ::fcntl(fd_, F_OFD_SETLK, &lk);
  }
  if (own_fd_ && fd_ >= 0) ::close(fd_);
}

// ------------------------------------------------------------------- journaling file driver
//
// A POSIX file driver (like HDF5's sec2) that never overwrites, outside a journal, a byte that
// the file's last completed flush may reference. Writes to bytes below the "committed" end (the
// file's size at open, then its end of allocation after every completed flush) are kept in
// memory, page by page, and read back from there. When HDF5 finishes a flush (the driver's flush
// callback runs after every metadata write of H5Fflush and H5Fclose), the driver
//   1. fsyncs the file (the new data above the committed end is durable),
//   2. writes those pages to FILE.journal with a checksum, fsyncs it,
//   3. writes the pages into the file, fsyncs it, and
//   4. removes the journal.
// A process killed before step 2 is complete leaves the file as of its previous flush (plus
// unreferenced bytes at the end); one killed after it leaves a complete journal, which the next
// open applies (a writer) or reads through (a reader). Every fsync obeys SHEARCELL_NO_FSYNC.
namespace {

constexpr std::uint64_t kPage = 4096;
constexpr char kJournalMagic[8] = {'S', 'H', 'J', 'R', 'N', 'L', '0', '1'};
constexpr char kJournalEnd[8] = {'S', 'H', 'J', 'R', 'N', 'E', 'N', 'D'};

struct Page {
  std::vector<unsigned char> bytes = std::vector<unsigned char>(kPage, 0);
  std::uint64_t valid = 0;  // bytes of the page that belong to the file
};

struct JournalFile {
  H5FD_t pub;  // must come first: HDF5 sees a JournalFile as an H5FD_t
  int fd = -1;
  bool writable = false;
  std::string path;
  haddr_t eoa = 0, eof = 0;
  std::uint64_t committed = 0;            // bytes [0, committed) may be referenced by the file on disk
  std::map<std::uint64_t, Page> pending;  // page index -> new contents, not yet in the file
  bool failed = false;  // a write failed: what HDF5 flushes next may point at missing data
  int failed_errno = 0;
  bool salvage = false;        // File::open_salvage: the file may be cut short
  std::uint64_t real_eof = 0;  // its size on disk (salvage)
  dev_t dev = 0;
  ino_t ino = 0;
};

constexpr std::uint64_t kFnvSeed = fnv1a_seed;

herr_t push_errno(const char* func, hid_t minor, const char* what, const std::string& path, int err) {
  H5Epush2(H5E_DEFAULT, __FILE__, func, __LINE__, H5E_ERR_CLS, H5E_VFL, minor,
           "%s: file = '%s', errno = %d, error message = '%s'", what, path.c_str(), err, std::strerror(err));
  return -1;
}

bool write_all(int fd, const void* buf, std::size_t n, std::uint64_t off) {
  const auto* p = static_cast<const unsigned char*>(buf);
  while (n > 0) {
    const ssize_t w = ::pwrite(fd, p, n, static_cast<off_t>(off));
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      if (w == 0) errno = EIO;
      return false;
    }
    p += w;
    n -= static_cast<std::size_t>(w);
    off += static_cast<std::uint64_t>(w);
  }
  return true;
}

// Reads [off, off + n) from the file itself, zeros past its end.
bool read_all(int fd, void* buf, std::size_t n, std::uint64_t off) {
  auto* p = static_cast<unsigned char*>(buf);
  while (n > 0) {
    const ssize_t r = ::pread(fd, p, n, static_cast<off_t>(off));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return false;
    if (r == 0) {
      std::memset(p, 0, n);
      return true;
    }
    p += r;
    n -= static_cast<std::size_t>(r);
    off += static_cast<std::uint64_t>(r);
  }
  return true;
}


void sync_dir_of(const std::string& path) {
  if (fsync_disabled()) return;
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

// The journal's pages if it is complete (magic, records, checksum, end mark), else nothing.
std::optional<std::map<std::uint64_t, Page>> read_journal(const std::string& jpath) {
  std::ifstream in(jpath, std::ios::binary);
  if (!in) return std::nullopt;
  std::vector<char> all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t trailer = 16;
  if (all.size() < 16 + trailer || std::memcmp(all.data(), kJournalMagic, 8) != 0 ||
      std::memcmp(all.data() + all.size() - 8, kJournalEnd, 8) != 0)
    return std::nullopt;
  std::uint64_t stored;
  std::memcpy(&stored, all.data() + all.size() - trailer, 8);
  if (fnv1a(kFnvSeed, all.data(), all.size() - trailer) != stored) return std::nullopt;
  std::map<std::uint64_t, Page> pages;
  std::uint64_t count;
  std::memcpy(&count, all.data() + 8, 8);
  std::size_t pos = 16;
  for (std::uint64_t k = 0; k < count; ++k) {
    std::uint64_t index, valid;
    if (pos + 16 > all.size() - trailer) return std::nullopt;
    std::memcpy(&index, all.data() + pos, 8);
    std::memcpy(&valid, all.data() + pos + 8, 8);
    pos += 16;
    if (valid > kPage || pos + valid > all.size() - trailer) return std::nullopt;
    Page& p = pages[index];
    std::memcpy(p.bytes.data(), all.data() + pos, valid);
    p.valid = valid;
    pos += valid;
  }
  if (pos != all.size() - trailer) return std::nullopt;
  return pages;
}

bool write_pages(int fd, const std::map<std::uint64_t, Page>& pages) {
  for (const auto& [index, page] : pages)
    if (page.valid > 0 && !write_all(fd, page.bytes.data(), page.valid, index * kPage)) return false;
  return true;
}

herr_t jf_close(H5FD_t* f);

// Set by File::open_salvage around its H5Fopen (one thread opens files).
bool g_open_salvage = false;

H5FD_t* jf_open(const char* name, unsigned flags, hid_t, haddr_t maxaddr) {
  if (!name || !*name || maxaddr == 0 || maxaddr == HADDR_UNDEF) {
    H5Epush2(H5E_DEFAULT, __FILE__, "jf_open", __LINE__, H5E_ERR_CLS, H5E_ARGS, H5E_BADVALUE, "invalid file name or address");
    return nullptr;
  }
  int o = (flags & H5F_ACC_RDWR) ? O_RDWR : O_RDONLY;
  if (flags & H5F_ACC_CREAT) o |= O_CREAT;
  if (flags & H5F_ACC_EXCL) o |= O_EXCL;
  const int fd = ::open(name, o | O_CLOEXEC, 0666);
  if (fd < 0) {
    push_errno("jf_open", H5E_CANTOPENFILE, "unable to open file", name, errno);
    return nullptr;
  }
  auto* f = new JournalFile;
  f->fd = fd;
  f->path = name;
  f->writable = (flags & H5F_ACC_RDWR) != 0;
  f->salvage = g_open_salvage;
  // A writer locks the file before it touches anything of it, its journal included: a second
  // writer (a resume started during a running run's flush) must not finish or remove the journal
  // of the flush the first is in the middle of.
  if (f->writable && ::flock(fd, LOCK_EX | LOCK_NB) != 0 && errno != ENOSYS) {
    const int err = errno;
    jf_close(&f->pub);
    H5Epush2(H5E_DEFAULT, __FILE__, "jf_open", __LINE__, H5E_ERR_CLS, H5E_VFL, H5E_CANTLOCKFILE,
             "unable to lock file: file = '%s', errno = %d, error message = '%s'", name, err, std::strerror(err));
    return nullptr;
  }
  if ((flags & H5F_ACC_TRUNC) && ::ftruncate(fd, 0) != 0) {
    const int err = errno;
    jf_close(&f->pub);
    push_errno("jf_open", H5E_CANTOPENFILE, "unable to truncate file", name, err);
    return nullptr;
  }
  const std::string jpath = journal_path(name);
  if (flags & H5F_ACC_TRUNC) {
    ::unlink(jpath.c_str());  // a journal for the old contents must never touch the new file
  } else if (std::optional<std::map<std::uint64_t, Page>> pages = read_journal(jpath)) {
    if (f->writable) {
      // The last flush wrote its journal but was stopped before it finished: finish it now (as a
      // commit: readers opening meanwhile wait).
      CommitLock commit(fd, F_WRLCK, kWriterWait);
      if (!write_pages(fd, *pages) || (!fsync_disabled() && ::fsync(fd) != 0)) {
        const int err = errno;
        jf_close(&f->pub);
        push_errno("jf_open", H5E_WRITEERROR, "unable to apply the flush journal", name, err);
        return nullptr;
      }
      ::unlink(jpath.c_str());
    } else {
      f->pending = std::move(*pages);  // readers see the completed flush without writing
    }
  } else if (f->writable) {
    ::unlink(jpath.c_str());  // an incomplete journal: its flush never touched the file
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    jf_close(&f->pub);
    push_errno("jf_open", H5E_CANTOPENFILE, "unable to stat file", name, err);
    return nullptr;
  }
  f->dev = st.st_dev;
  f->ino = st.st_ino;
  f->eof = static_cast<haddr_t>(st.st_size);
  f->real_eof = f->eof;
  for (const auto& [index, page] : f->pending) f->eof = std::max<haddr_t>(f->eof, index * kPage + page.valid);
  f->committed = f->eof;
  return &f->pub;
}

herr_t jf_close(H5FD_t* pub) {
  auto* f = reinterpret_cast<JournalFile*>(pub);
  const int r = f->fd >= 0 ? ::close(f->fd) : 0;
  const int err = errno;
  const std::string path = f->path;
  delete f;
  return r == 0 ? 0 : push_errno("jf_close", H5E_CANTCLOSEFILE, "unable to close file", path, err);
}

int jf_cmp(const H5FD_t* a, const H5FD_t* b) {
  const auto* x = reinterpret_cast<const JournalFile*>(a);
  const auto* y = reinterpret_cast<const JournalFile*>(b);
  if (x->dev != y->dev) return x->dev < y->dev ? -1 : 1;
  if (x->ino != y->ino) return x->ino < y->ino ? -1 : 1;
  return 0;
}

herr_t jf_query(const H5FD_t*, unsigned long* flags) {
  if (flags)
    *flags = H5FD_FEAT_AGGREGATE_METADATA | H5FD_FEAT_ACCUMULATE_METADATA | H5FD_FEAT_DATA_SIEVE |
             H5FD_FEAT_AGGREGATE_SMALLDATA | H5FD_FEAT_POSIX_COMPAT_HANDLE | H5FD_FEAT_DEFAULT_VFD_COMPATIBLE;
  return 0;
}

haddr_t jf_get_eoa(const H5FD_t* pub, H5FD_mem_t) { return reinterpret_cast<const JournalFile*>(pub)->eoa; }
herr_t jf_set_eoa(H5FD_t* pub, H5FD_mem_t, haddr_t addr) {
  reinterpret_cast<JournalFile*>(pub)->eoa = addr;
  return 0;
}
haddr_t jf_get_eof(const H5FD_t* pub, H5FD_mem_t) {
  const auto* f = reinterpret_cast<const JournalFile*>(pub);
  // A salvaged file claims to reach as far as its metadata says, so that HDF5 opens it; jf_read
  // refuses what lies beyond its real end.
  return f->salvage ? std::max<haddr_t>(f->eof, haddr_t{1} << 62) : f->eof;
}

herr_t jf_get_handle(H5FD_t* pub, hid_t, void** handle) {
  *handle = &reinterpret_cast<JournalFile*>(pub)->fd;
  return 0;
}

herr_t jf_read(H5FD_t* pub, H5FD_mem_t, hid_t, haddr_t addr, size_t size, void* buf) {
  auto* f = reinterpret_cast<JournalFile*>(pub);
  if (f->salvage && addr + size > f->real_eof) {
    H5Epush2(H5E_DEFAULT, __FILE__, "jf_read", __LINE__, H5E_ERR_CLS, H5E_VFL, H5E_TRUNCATED,
             "read past the end of a cut file: addr = %llu, size = %zu, eof = %llu", static_cast<unsigned long long>(addr),
             size, static_cast<unsigned long long>(f->real_eof));
    return -1;
  }
  auto* out = static_cast<unsigned char*>(buf);
  std::uint64_t pos = addr;
  const std::uint64_t end = addr + size;
  for (auto it = f->pending.lower_bound(addr / kPage); it != f->pending.end() && it->first * kPage < end; ++it) {
    const std::uint64_t p0 = it->first * kPage, p1 = p0 + kPage;
    if (p0 > pos && !read_all(f->fd, out + (pos - addr), p0 - pos, pos))
      return push_errno("jf_read", H5E_READERROR, "file read failed", f->path, errno);
    const std::uint64_t from = std::max(pos, p0), to = std::min(end, p1);
    std::memcpy(out + (from - addr), it->second.bytes.data() + (from - p0), to - from);
    pos = to;
  }
  if (pos < end && !read_all(f->fd, out + (pos - addr), end - pos, pos))
    return push_errno("jf_read", H5E_READERROR, "file read failed", f->path, errno);
  return 0;
}

herr_t jf_write(H5FD_t* pub, H5FD_mem_t, hid_t, haddr_t addr, size_t size, const void* buf) {
  auto* f = reinterpret_cast<JournalFile*>(pub);
  const auto* in = static_cast<const unsigned char*>(buf);
  const std::uint64_t end = addr + size;
  // Pages that start below the committed end go to memory; the rest straight to the file.
  const std::uint64_t protected_end = (f->committed + kPage - 1) / kPage * kPage;
  std::uint64_t pos = addr;
  while (pos < end && pos < protected_end) {
    const std::uint64_t index = pos / kPage, p0 = index * kPage;
    auto it = f->pending.find(index);
    if (it == f->pending.end()) {
      Page page;
      page.valid = f->eof > p0 ? std::min<std::uint64_t>(kPage, f->eof - p0) : 0;
      if (page.valid > 0 && !read_all(f->fd, page.bytes.data(), page.valid, p0))
        return push_errno("jf_write", H5E_READERROR, "file read failed", f->path, errno);
      it = f->pending.emplace(index, std::move(page)).first;
    }
    const std::uint64_t to = std::min(end, p0 + kPage);
    std::memcpy(it->second.bytes.data() + (pos - p0), in + (pos - addr), to - pos);
    it->second.valid = std::max(it->second.valid, to - p0);
    pos = to;
  }
  if (pos < end && !write_all(f->fd, in + (pos - addr), end - pos, pos)) {
    f->failed = true;
    f->failed_errno = errno;
    return push_errno("jf_write", H5E_WRITEERROR, "file write failed", f->path, errno);
  }
  f->eof = std::max<haddr_t>(f->eof, end);
  return 0;
}

// Applies the pending pages through the journal (see above).
herr_t jf_flush(H5FD_t* pub, hid_t, hbool_t) {
  auto* f = reinterpret_cast<JournalFile*>(pub);
  if (!f->writable) return 0;
  // After a failed write (disk full) nothing more is committed: the file stays as of its last
  // completed flush, which is what a resume needs.
  if (f->failed)
    return push_errno("jf_flush", H5E_WRITEERROR, "not flushed after an earlier write failed", f->path, f->failed_errno);
  const bool sync = !fsync_disabled();
  if (!f->pending.empty()) {
    if (sync && ::fsync(f->fd) != 0) return push_errno("jf_flush", H5E_WRITEERROR, "unable to sync file", f->path, errno);
    // From the journal's creation to its removal, bytes a reader may rely on change: readers
    // opening now wait (CommitLock), and those already open re-read under it.
    CommitLock commit(f->fd, F_WRLCK, kWriterWait);
    const std::string jpath = journal_path(f->path);
    std::vector<unsigned char> j(kJournalMagic, kJournalMagic + 8);
    const auto put = [&j](const void* p, std::size_t n) {
      j.insert(j.end(), static_cast<const unsigned char*>(p), static_cast<const unsigned char*>(p) + n);
    };
    const std::uint64_t count = f->pending.size();
    put(&count, 8);
    for (const auto& [index, page] : f->pending) {
      put(&index, 8);
      put(&page.valid, 8);
      put(page.bytes.data(), page.valid);
    }
    const std::uint64_t sum = fnv1a(kFnvSeed, j.data(), j.size());
    put(&sum, 8);
    put(kJournalEnd, 8);
    const int jfd = ::open(jpath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0666);
    if (jfd < 0) return f->failed = true, f->failed_errno = errno, push_errno("jf_flush", H5E_WRITEERROR, "unable to create the flush journal", jpath, errno);
    if (!write_all(jfd, j.data(), j.size(), 0) || (sync && ::fsync(jfd) != 0)) {
      const int err = errno;
      ::close(jfd);
      ::unlink(jpath.c_str());  // incomplete: the file itself is still as of its last flush
      f->failed = true;
      f->failed_errno = err;
      return push_errno("jf_flush", H5E_WRITEERROR, "unable to write the flush journal", jpath, err);
    }
    ::close(jfd);
    sync_dir_of(f->path);
    if (!write_pages(f->fd, f->pending) || (sync && ::fsync(f->fd) != 0)) {
      f->failed = true;  // the complete journal stays: the next open finishes this flush
      f->failed_errno = errno;
      return push_errno("jf_flush", H5E_WRITEERROR, "file write failed", f->path, f->failed_errno);
    }
    ::unlink(jpath.c_str());
    f->pending.clear();
  } else if (sync && ::fsync(f->fd) != 0) {
    return push_errno("jf_flush", H5E_WRITEERROR, "unable to sync file", f->path, errno);
  }
  f->committed = f->eoa;
  return 0;
}

// Sets the file's size to its end of allocation, but never cuts committed bytes.
herr_t jf_truncate(H5FD_t* pub, hid_t, hbool_t) {
  auto* f = reinterpret_cast<JournalFile*>(pub);
  if (!f->writable || f->failed) return 0;
  const std::uint64_t size = std::max<std::uint64_t>(f->eoa, f->committed);
  if (size != f->eof) {
    if (::ftruncate(f->fd, static_cast<off_t>(size)) != 0) {
      f->failed = true;
      f->failed_errno = errno;
      return push_errno("jf_truncate", H5E_SEEKERROR, "unable to extend or truncate file", f->path, errno);
    }
    f->eof = size;
  }
  return 0;
}

herr_t jf_lock(H5FD_t* pub, hbool_t rw) {
  auto* f = reinterpret_cast<JournalFile*>(pub);
  if (::flock(f->fd, (rw ? LOCK_EX : LOCK_SH) | LOCK_NB) != 0) {
    if (errno == ENOSYS) return 0;
    return push_errno("jf_lock", H5E_CANTLOCKFILE, "unable to lock file", f->path, errno);
  }
  return 0;
}
herr_t jf_unlock(H5FD_t* pub) {
  auto* f = reinterpret_cast<JournalFile*>(pub);
  if (::flock(f->fd, LOCK_UN) != 0 && errno != ENOSYS)
    return push_errno("jf_unlock", H5E_CANTUNLOCKFILE, "unable to unlock file", f->path, errno);
  return 0;
}

const H5FD_class_t kJournalClass = {
    "shearcell_journal",                                        // name
    static_cast<haddr_t>((std::uint64_t{1} << 63) - 1),         // maxaddr
    H5F_CLOSE_WEAK,                                             // fc_degree
    nullptr, nullptr, nullptr, nullptr,                         // terminate, sb_size, sb_encode, sb_decode
    0, nullptr, nullptr, nullptr,                               // fapl_size, fapl_get, fapl_copy, fapl_free
    0, nullptr, nullptr,                                        // dxpl_size, dxpl_copy, dxpl_free
    jf_open, jf_close, jf_cmp, jf_query,
    nullptr,                                                    // get_type_map
    nullptr, nullptr,                                           // alloc, free
    jf_get_eoa, jf_set_eoa, jf_get_eof, jf_get_handle,
    jf_read, jf_write, jf_flush, jf_truncate, jf_lock, jf_unlock,
    H5FD_FLMAP_DICHOTOMY,
};

hid_t journal_driver_id() {
  static const hid_t id = H5FDregister(&kJournalClass);
  return id;
}

}  // namespace

hid_t driver() { return journal_driver_id(); }

SalvageOpen::SalvageOpen() { g_open_salvage = true; }
SalvageOpen::~SalvageOpen() { g_open_salvage = false; }

bool journal_complete(const std::string& jpath) { return read_journal(jpath).has_value(); }

}  // namespace shearcell::h5::journal

namespace shearcell::h5 {

// SHEARCELL_NO_FSYNC=1 (tests, scratch runs) skips every fsync: files still survive a killed
// process (the kernel holds the pages), only a machine crash could lose the newest ones.
bool fsync_disabled() {
  static const bool skip = [] {
    const char* v = std::getenv("SHEARCELL_NO_FSYNC");
    return v != nullptr && *v != '\0' && *v != '0';
  }();
  return skip;
}

}  // namespace shearcell::h5
