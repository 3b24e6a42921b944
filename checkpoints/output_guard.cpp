#include "checkpoints/output_guard.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <optional>
#include <system_error>

#include "checkpoints/h5.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

namespace shearcell {

namespace fs = std::filesystem;

namespace {

bool same_file(const struct stat& a, const struct stat& b) { return a.st_dev == b.st_dev && a.st_ino == b.st_ino; }

std::optional<struct stat> stat_of(const fs::path& p) {
  struct stat st {};
  if (::stat(p.c_str(), &st) != 0) return std::nullopt;
  return st;
}

// p as an absolute path with its directory resolved (symlinks, ".", "..") and its own name
// kept: where a file of that name lands, whether it exists or not.
fs::path located(const fs::path& p) {
  std::error_code ec;
  const fs::path abs = fs::absolute(p, ec);
  if (ec) return p.lexically_normal();
  const fs::path dir = fs::weakly_canonical(abs.parent_path(), ec);
  return (ec ? abs.parent_path() : dir) / abs.filename();
}

bool present(const fs::path& p) {
  std::error_code ec;
  return fs::exists(fs::symlink_status(p, ec));
}

bool holds_checkpoints(const fs::path& dir) {
  std::error_code ec;
  for (fs::directory_iterator it(dir / "checkpoints", ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() > 8 && name.compare(0, 5, "ckpt-") == 0 && name.compare(name.size() - 3, 3, ".h5") == 0)
      return true;
  }
  return false;
}

bool is_run_dir(const fs::path& dir) {
  return present(dir / "run.h5") || present(dir / "run.h5.part") || present(dir / "run.lock") || holds_checkpoints(dir);
}

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

enum class Owned { no, run_file, checkpoints };

Owned owned_by_run(const fs::path& where) {
  const std::string name = where.filename().string();
  // run.h5 and everything named after it (.part, .chunks, .journal, .damaged-K, .aside-K, .repair).
  const bool run_name = name.compare(0, 6, "run.h5") == 0 || name == "run.lock" || name == "run.log" ||
                        ends_with(name, ".journal") || ends_with(name, ".chunks");
  if (run_name && is_run_dir(where.parent_path())) return Owned::run_file;
  // checkpoints/, and the checkpoints.aside-K a restart keeps
  for (fs::path a = where.parent_path(); !a.empty() && a != a.root_path(); a = a.parent_path())
    if (a.filename().string().compare(0, 11, "checkpoints") == 0 && is_run_dir(a.parent_path())) return Owned::checkpoints;
  return Owned::no;
}

enum class Content { other, run_file, checkpoint, unreadable_hdf5 };

Content content_of(const fs::path& file) {
  try {
    const h5::File f = h5::File::open_read(file);
    const h5::Group& root = f.root();
    if (root.has_attr("kind") && root.attr_string("kind") == "shearcell checkpoint") return Content::checkpoint;
    if (root.has_attr("format_version") && f.exists("/log/walls")) return Content::run_file;
    return Content::other;
  } catch (const FileError&) {
    // Not HDF5 at all (a CSV, a text file), or HDF5 that cannot be read: maybe a damaged run.
    return H5Fis_hdf5(file.c_str()) != 0 ? Content::unreadable_hdf5 : Content::other;
  }
}

// An existing `out` that even --force may not replace, and one that needs --force.
void check_existing(const fs::path& out, bool force) {
  struct stat lst {};
  if (::lstat(out.c_str(), &lst) != 0) return;  // nothing there (a dangling symlink is something)
  const std::string o = shown(out.string()) + ": --out ";
  const std::optional<struct stat> st = stat_of(out);
  if (st && S_ISREG(st->st_mode)) {
    switch (content_of(out)) {
      case Content::run_file:
        throw InputError(o + "is a shearcell run file; --force never replaces a run file or checkpoint");
      case Content::checkpoint:
        throw InputError(o + "is a shearcell checkpoint; --force never replaces a run file or checkpoint");
      case Content::unreadable_hdf5:
        if (force)
          throw InputError(o +
                           "is an HDF5 file that cannot be read (a damaged run file?); --force does not replace it");
        break;
      case Content::other:
        break;
    }
  }
  if (!force) throw InputError(o + "already exists; give --force to replace it");
  if (st && !S_ISREG(st->st_mode))
    throw InputError(o + "exists and is not a regular file; --force replaces only files");
}

// The temporary being written, for the signal handler: one at a time (the analyzer writes one
// output), in static storage because a handler may not allocate.
char g_tmp[4096];
char g_journal[4096 + 16];
volatile std::sig_atomic_t g_armed = 0;
constexpr int kSignals[] = {SIGINT, SIGTERM, SIGHUP};
struct sigaction g_previous[std::size(kSignals)];

extern "C" void remove_temporary(int sig) {
  if (g_armed) {
    ::unlink(g_tmp);
    ::unlink(g_journal);
  }
  for (std::size_t i = 0; i < std::size(kSignals); ++i)
    if (kSignals[i] == sig) ::sigaction(sig, &g_previous[i], nullptr);
  ::raise(sig);
}

void arm(const fs::path& tmp) {
  const std::string t = tmp.string(), j = t + ".journal";
  if (g_armed || j.size() >= sizeof g_journal) return;
  std::memcpy(g_tmp, t.c_str(), t.size() + 1);
  std::memcpy(g_journal, j.c_str(), j.size() + 1);
  struct sigaction sa {};
  sa.sa_handler = remove_temporary;
  sigemptyset(&sa.sa_mask);
  g_armed = 1;
  for (std::size_t i = 0; i < std::size(kSignals); ++i) ::sigaction(kSignals[i], &sa, &g_previous[i]);
}

// Holds SIGINT/SIGTERM/SIGHUP back while a temporary exists but is not armed yet.
class SignalsHeld {
 public:
  SignalsHeld() {
    sigset_t held;
    sigemptyset(&held);
    for (const int sig : kSignals) sigaddset(&held, sig);
    ::pthread_sigmask(SIG_BLOCK, &held, &previous_);
  }
  ~SignalsHeld() { ::pthread_sigmask(SIG_SETMASK, &previous_, nullptr); }
  SignalsHeld(const SignalsHeld&) = delete;
  SignalsHeld& operator=(const SignalsHeld&) = delete;

 private:
  sigset_t previous_;
};

void disarm(const fs::path& tmp) {
  if (!g_armed || tmp.string() != g_tmp) return;
  g_armed = 0;
  for (std::size_t i = 0; i < std::size(kSignals); ++i) ::sigaction(kSignals[i], &g_previous[i], nullptr);
}

// rename(from, to) unless `to` exists; false (EEXIST) if it does.
bool rename_no_replace(const fs::path& from, const fs::path& to) {
  int r = ::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), RENAME_NOREPLACE);
  if (r != 0 && (errno == EINVAL || errno == ENOSYS)) {
    // A file system without renameat2's flags: a hard link fails as well if `to` exists.
    r = ::link(from.c_str(), to.c_str());
    if (r == 0) ::unlink(from.c_str());
  }
  if (r == 0) return true;
  if (errno == EEXIST) return false;
  throw FileError(shown(to.string()) + ": cannot write the result: cannot rename " + shown(from.string()) +
                  " onto it: " + std::strerror(errno));
}

}  // namespace

void check_output(const fs::path& out, const std::vector<fs::path>& inputs, bool force) {
  const std::string o = shown(out.string()) + ": --out ";
  const std::optional<struct stat> out_st = stat_of(out);
  const fs::path where = located(out);
  for (const fs::path& in : inputs) {
    const std::optional<struct stat> in_st = stat_of(in);
    if (out_st && in_st && same_file(*out_st, *in_st))
      throw InputError(o + "is the input " + shown(in.string()) + " (the same file); choose another name");
    // The reader applies a completed INPUT.journal: it is part of the input. By name, as the
    // driver finds it (beside the path given and beside the file a symlink points to).
    fs::path journal = in;
    journal += ".journal";
    const std::optional<struct stat> j_st = stat_of(journal);
    std::error_code ec;
    fs::path real_journal = fs::canonical(in, ec);
    real_journal += ".journal";
    if ((out_st && j_st && same_file(*out_st, *j_st)) || where == located(journal) || (!ec && where == real_journal))
      throw InputError(o + "is the flush journal of the input " + shown(in.string()) + "; choose another name");
  }
  switch (owned_by_run(where)) {
    case Owned::run_file:
      throw InputError(o +
                       "is a file of a shearcell run (run.h5*, *.journal, *.chunks, run.lock, run.log); "
                       "choose another name");
    case Owned::checkpoints:
      throw InputError(o + "is inside a shearcell run's checkpoints/; choose another place");
    case Owned::no:
      break;
  }
  check_existing(out, force);
}

OutputFile::OutputFile(const fs::path& out, bool replace) : out_(out), replace_(replace) {
  const mode_t mask = ::umask(0);
  ::umask(mask);
  const SignalsHeld held;
  // A unique name of our own (mkstemp opens with O_EXCL) whose flush journal is not taken
  // either: the HDF5 writer creates and removes TMP.journal.
  for (int attempt = 0; attempt < 100; ++attempt) {
    std::string name = out.string() + ".tmp-XXXXXX";
    const int fd = ::mkstemp(name.data());
    if (fd < 0)
      throw FileError(shown(out.string()) + ": cannot write the result: cannot create a temporary beside it (" +
                      std::strerror(errno) + ")");
    ::fchmod(fd, 0666 & ~mask);
    ::close(fd);
    if (!present(name + ".journal")) {
      tmp_ = name;
      arm(tmp_);
      return;
    }
    ::unlink(name.c_str());
  }
  throw FileError(shown(out.string()) + ": cannot write the result: no free temporary name beside it");
}

OutputFile::~OutputFile() {
  if (done_) return;
  std::error_code ec;
  fs::remove(tmp_, ec);
  fs::path journal = tmp_;
  journal += ".journal";
  fs::remove(journal, ec);
  disarm(tmp_);
}

void OutputFile::commit() {
  h5::sync_path(tmp_);
  if (replace_) {
    check_existing(out_, true);  // it may have changed while the result was computed
    std::error_code ec;
    fs::rename(tmp_, out_, ec);
    if (ec)
      throw FileError(shown(out_.string()) + ": cannot write the result: cannot rename " + shown(tmp_.string()) +
                      " onto it: " + ec.message());
  } else if (!rename_no_replace(tmp_, out_)) {
    throw FileError(shown(out_.string()) +
                    ": cannot write the result: the file appeared while it was computed (give --force to replace it)");
  }
  done_ = true;
  disarm(tmp_);
  const fs::path dir = out_.parent_path();
  h5::sync_path(dir.empty() ? fs::path(".") : dir);
}

}  // namespace shearcell
