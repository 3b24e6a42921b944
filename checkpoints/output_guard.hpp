#pragma once
// What an output file may replace, and how it is written so that it never replaces anything
// else (docs/analysis-results.md, "Outputs").
//
// check_output() runs before any work and refuses (InputError, one line naming the path):
//  * an output that is one of the inputs (the same file by device and inode, so hard links,
//    symlinks and ./a/../x are caught) or an input's flush journal (INPUT.journal);
//  * a file a run directory owns: in a directory holding run.h5, run.h5.part, run.lock or
//    checkpoints/ckpt-*.h5, the names run.h5, run.h5.part, *.journal, run.lock, run.log,
//    run.h5.damaged*, and anything under its checkpoints/;
//  * a shearcell run file (root attribute format_version and group /log/walls) or checkpoint
//    (root attribute kind = "shearcell checkpoint") wherever it lies, even with `force`; with
//    it, also HDF5 that cannot be read (it may be a damaged run file);
//  * any other existing file unless `force`, and with it anything but a regular file.
//
// OutputFile writes through a temporary of its own beside the output (OUT.tmp-XXXXXX, made
// with O_EXCL, so it is never an existing file) and renames it onto OUT on commit(); without
// `replace` it refuses, at that moment, an OUT that has appeared meanwhile. Until then the
// destructor, and a SIGINT/SIGTERM/SIGHUP, remove only that temporary (and its flush journal).
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/text.hpp"

namespace shearcell {

void check_output(const std::filesystem::path& out, const std::vector<std::filesystem::path>& inputs, bool force);

class OutputFile {
 public:
  OutputFile(const std::filesystem::path& out, bool replace);
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  const std::filesystem::path& temporary() const { return tmp_; }
  // The temporary (written and closed by the caller) becomes OUT.
  void commit();

 private:
  std::filesystem::path out_, tmp_;
  bool replace_;
  bool done_ = false;
};

// Text through an OutputFile: a temporary of its own, renamed onto OUT by commit(); removed by
// the destructor otherwise.
class AtomicText {
 public:
  AtomicText(const std::filesystem::path& out, bool replace) : output_(out, replace), f_(output_.temporary(), std::ios::binary) {
    if (!f_) throw FileError(shown(out.string()) + ": cannot write the result (" + std::strerror(errno) + ")");
  }
  std::ofstream& stream() { return f_; }
  void commit() {
    f_.close();
    if (!f_) throw FileError(shown(output_.temporary().string()) + ": cannot write the result: write failed");
    output_.commit();
  }

 private:
  OutputFile output_;
  std::ofstream f_;
};

}  // namespace shearcell
