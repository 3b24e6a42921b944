#include "engine/app/verify.hpp"

#include <cmath>
#include <cstdint>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "checkpoints/checkpoint_file.hpp"
#include "checkpoints/h5.hpp"
#include "checkpoints/run_file.hpp"
#include "engine/app/run_lock.hpp"
#include "core/error.hpp"

namespace fs = std::filesystem;

namespace shearcell {

namespace {

// What the walk over a run file found.
struct FileCheck {
  std::uint64_t datasets = 0, checksummed = 0, values = 0;
  std::vector<std::string> problems;
};

// Datasets whose values must be non-decreasing (times) and those that may hold NaN: a profile
// bin's volume fraction when the bin was never inside the cell, and the scaled velocity when
// Omega_top = 0 (docs/run-file.md).
bool is_time_column(const std::string& path) {
  return path == "/log/walls/t" || path == "/series/t" || path == "/controller/t" || path == "/snapshots/t" ||
         path == "/profiles/t_from" || path == "/profiles/t_to";
}
bool may_be_nan(const std::string& path) {
  return path == "/profiles/y_nu" || path == "/profiles/r_nu" || path == "/profiles/y_vtheta_scaled" ||
         path == "/profiles/r_vtheta_scaled";
}

// Reads every row of a dataset in blocks (checksums are verified by the reads) and checks that
// its numbers are finite and, for a time column, in order.
void check_dataset(const h5::Dataset& ds, FileCheck& out) {
  const std::uint64_t n = ds.rows();
  if (n == 0 || ds.row_size() == 0) return;  // nothing stored, nothing to verify
  ++out.datasets;
  if (ds.checksummed()) ++out.checksummed;
  const std::size_t row = std::max<std::size_t>(ds.row_size(), 1);
  const std::uint64_t block = std::max<std::uint64_t>(1, (std::uint64_t{1} << 20) / row);
  double last = -INFINITY;
  for (std::uint64_t i0 = 0; i0 < n; i0 += block) {
    const std::uint64_t i1 = std::min(n, i0 + block);
    if (ds.type() != h5::Type::f64) {
      if (ds.type() == h5::Type::u8) ds.read<std::uint8_t>(i0, i1);
      else if (ds.type() == h5::Type::i32) ds.read<std::int32_t>(i0, i1);
      else if (ds.type() == h5::Type::i64) ds.read<std::int64_t>(i0, i1);
      else ds.read<std::uint64_t>(i0, i1);
      out.values += (i1 - i0) * row;
      continue;
    }
    const std::vector<double> v = ds.read<double>(i0, i1);
    out.values += v.size();
    for (std::size_t k = 0; k < v.size(); ++k) {
      const std::uint64_t r = i0 + k / row;
      if (!std::isfinite(v[k]) && !(std::isnan(v[k]) && may_be_nan(ds.path()))) {
        std::ostringstream m;
        m << ds.path() << ": row " << r << " holds " << v[k] << " (a non-finite number)";
        out.problems.push_back(m.str());
        return;
      }
      if (is_time_column(ds.path())) {
        if (v[k] < last) {
          std::ostringstream m;
          m.precision(17);
          m << ds.path() << ": row " << r << " (t = " << v[k] << " s) comes before the row above it (" << last << ")";
          out.problems.push_back(m.str());
          return;
        }
        last = v[k];
      }
    }
  }
}

void walk(const h5::Group& g, FileCheck& out) {
  for (const std::string& name : g.children()) {
    try {
      if (g.is_group(name))
        walk(g.open_group(name), out);
      else
        check_dataset(g.open_dataset(name), out);
    } catch (const FileError& e) {
      out.problems.push_back(e.what());
    }
  }
}

std::string plural(std::uint64_t n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

}  // namespace

Verdict verify_run(const fs::path& dir) {
  std::error_code ec;
  const std::string where = dir.string();
  if (!fs::is_directory(dir, ec)) return {false, where + ": damaged: not a directory (or missing)"};
  fs::path file = dir / "run.h5";
  if (!fs::exists(file, ec)) {
    if (fs::exists(dir / "run.h5.part", ec))
      return {false, where + ": damaged: the run stopped before its first checkpoint (only run.h5.part): start it "
                             "again with `shearcell run`"};
    return {false, where + ": damaged: no run here (no run.h5)"};
  }
  std::vector<std::string> problems, notes;
  // A live run goes on writing while it is read: its checkpoints are read first (each was saved
  // after the flush it records, so the run file opened afterwards holds at least its rows), and one
  // rotated away meanwhile is no damage.
  const long holder = RunLock::holder(dir);
  struct Read {
    std::string name;
    CheckpointData data;
  };
  std::vector<Read> checkpoints;
  std::vector<std::string> bad;
  const std::vector<CheckpointEntry> entries = CheckpointStore(dir, 1).list();
  for (const CheckpointEntry& e : entries) {
    try {
      checkpoints.push_back({e.path.filename().string(), read_checkpoint_file(e.path)});
    } catch (const FileError& err) {
      if (holder != 0 && !fs::exists(e.path, ec)) continue;
      bad.push_back(err.what());
    }
  }
  RunLengths lengths;
  RunHeader header;
  FileCheck fc;
  bool readable = false;
  try {
    RunFileReader reader(file);
    header = reader.header();
    lengths = reader.lengths();
    walk(reader.file().root(), fc);
    readable = true;
  } catch (const FileError& e) {
    problems.push_back(e.what());
  }
  for (const std::string& p : fc.problems) problems.push_back("run.h5: " + p);
  if (readable && fc.checksummed < fc.datasets)
    notes.push_back(plural(fc.datasets - fc.checksummed, "dataset", "datasets") +
                    " without checksums (written by a shearcell before 0.2): their bytes cannot be verified");

  // Each checkpoint against the run file it belongs to.
  std::uint64_t valid = 0;
  double newest_t = NAN;
  for (const Read& c : checkpoints) {
    const RunLengths& l = c.data.run_lengths;
    if (readable && c.data.config != header.config) {
      bad.push_back(c.name + ": holds another run's configuration than run.h5");
    } else if (readable && (l.walls > lengths.walls || l.series > lengths.series || l.controller > lengths.controller ||
                            l.profiles > lengths.profiles || l.snapshots > lengths.snapshots)) {
      bad.push_back(c.name + ": expects more rows than run.h5 holds (run.h5 cut short?)");
    } else {
      if (valid == 0) newest_t = c.data.t;
      ++valid;
    }
  }
  if (valid == 0)
    problems.push_back(entries.empty() ? std::string("no checkpoint (checkpoints/ is empty or missing): the run cannot be "
                                                     "resumed")
                                       : "no valid checkpoint (" + (bad.empty() ? std::string("none left") : bad.front()) +
                                             ")");
  else if (!bad.empty())
    notes.push_back(plural(bad.size(), "checkpoint", "checkpoints") + " unusable (" + bad.front() + ")");

  switch (h5::journal_state(file)) {
    case h5::JournalState::complete: notes.push_back("a flush journal that the next resume completes"); break;
    case h5::JournalState::incomplete: notes.push_back("an interrupted flush's journal (ignored)"); break;
    case h5::JournalState::none: break;
  }
  if (holder != 0) notes.push_back("running" + (holder > 0 ? " (pid " + std::to_string(holder) + ")" : std::string()));

  std::ostringstream line;
  line.precision(6);
  if (!problems.empty()) {
    line << where << ": damaged: " << problems.front();
    if (problems.size() > 1) line << " (and " << plural(problems.size() - 1, "more problem", "more problems") << ")";
    return {false, line.str()};
  }
  line << where << ": ok: run.h5 (t = " << header.t_start << " ... " << header.t_end << " s, "
       << plural(lengths.walls, "wall record", "wall records") << "; every value of " << fc.datasets
       << " datasets read, " << fc.checksummed << " against their checksums), "
       << plural(valid, "valid checkpoint", "valid checkpoints") << " (newest t = " << newest_t << " s)";
  for (const std::string& n : notes) line << "; " << n;
  return {true, line.str()};
}

int command_verify(const std::string& dir, std::ostream& out) {
  const Verdict v = verify_run(dir);
  out << v.line << "\n";
  return v.ok ? 0 : 4;
}

}  // namespace shearcell
