#include "engine/app/repair.hpp"

#include <optional>
#include <ostream>
#include <sstream>
#include <vector>

#include <fcntl.h>
#include <unistd.h>

#include "checkpoints/checkpoint_file.hpp"
#include "checkpoints/chunk_map.hpp"
#include "checkpoints/h5.hpp"
#include "checkpoints/run_file.hpp"
#include "engine/app/run_lock.hpp"
#include "core/error.hpp"

namespace fs = std::filesystem;

namespace shearcell {

namespace {

fs::path journal_of(const fs::path& file) { return fs::path(file.string() + ".journal"); }

// The first name FILE.SUFFIX-K that is free.
fs::path free_name(const fs::path& file, const std::string& suffix) {
  std::error_code ec;
  for (int k = 1;; ++k) {
    fs::path p = file.string() + "." + suffix + "-" + std::to_string(k);
    if (!fs::exists(p, ec)) return p;
  }
}

// Reads every row up to the reader's (restricted) lengths: FileError if any is unreadable.
void read_all(const RunFileReader& r) {
  WallLogCursor c = r.walls();
  WallColumns cols;
  while (c.next(cols)) {
  }
  r.series();
  r.controller();
  r.profiles();
  for (std::uint64_t k = 0; k < r.lengths().snapshots; ++k) r.snapshot(k);
}

// A new run file at `to` holding the first `lengths` rows of every table of `from`.
void copy_prefix(const RunFileReader& from, const fs::path& to, double t_end) {
  RunHeader header = from.header();
  header.t_end = t_end;
  RunLayout layout;
  layout.y_edges = from.file().dataset("/profiles/y_edges").read<double>();
  layout.r_edges = from.file().dataset("/profiles/r_edges").read<double>();
  layout.diameters = from.snapshot_diameters();
  layout.glued = from.glued();
  RunFileWriter w = RunFileWriter::create(to, header, layout);
  WallLogCursor c = from.walls();
  WallColumns cols;
  while (c.next(cols)) w.append_walls(cols);
  for (const SeriesRow& row : from.series()) w.append_series(row);
  for (const ControllerRow& row : from.controller()) w.append_controller(row);
  for (const ProfileWindow& win : from.profiles().windows) w.append_profile(win);
  for (std::uint64_t k = 0; k < from.lengths().snapshots; ++k) {
    const Snapshot s = from.snapshot(k);
    w.append_snapshot(s.t, s.r, s.v, s.w);
  }
  w.set_t_end(t_end);
  w.close();
}

// The run file `to` rebuilt from the chunks of `damaged` that the chunk map places at the flush of
// `lengths`: each copied as stored (its checksum with it), then every value read back against its
// checksum. FileError when a chunk is missing, cut off or damaged.
void copy_mapped_chunks(const fs::path& damaged, const ChunkMap& map, const RunLengths& lengths, double t_end,
                        const fs::path& to) {
  const std::optional<std::vector<std::vector<ChunkEntry>>> chunks = chunks_at(map, lengths);
  if (!chunks) throw FileError(chunk_map_path(damaged).string() + ": no record of the checkpoint's flush");
  RunHeader header = RunFileReader::salvage(damaged).header();
  header.t_end = t_end;
  RunLayout layout;  // sizes only: the values come with the chunks
  for (const ChunkMapDataset& d : map.datasets) {
    std::vector<double>* v = d.path == "/profiles/y_edges" ? &layout.y_edges
                             : d.path == "/profiles/r_edges" ? &layout.r_edges
                             : d.path == "/snapshots/d"      ? &layout.diameters
                             : d.path == "/glued/x"          ? &layout.glued.x
                             : d.path == "/glued/y"          ? &layout.glued.y
                             : d.path == "/glued/z"          ? &layout.glued.z
                             : d.path == "/glued/d"          ? &layout.glued.d
                                                             : nullptr;
    if (v) v->assign(d.fixed_rows, 0.0);
  }
  RunFileWriter::create(to, header, layout).close();
  const int fd = ::open(damaged.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw FileError(damaged.string() + ": cannot open");
  try {
    h5::File f = h5::File::open_write(to);
    std::vector<unsigned char> bytes;
    for (std::size_t i = 0; i < map.datasets.size(); ++i) {
      const ChunkMapDataset& d = map.datasets[i];
      h5::Dataset ds = f.dataset(d.path);
      if (ds.chunk_rows() != d.chunk_rows)
        throw FileError(d.path + ": stored in chunks of " + std::to_string(d.chunk_rows) + " rows, this build writes " +
                        std::to_string(ds.chunk_rows()));
      const std::uint64_t rows = rows_of(d, lengths), n = (rows + d.chunk_rows - 1) / d.chunk_rows;
      if (d.table != ChunkTable::fixed) ds.resize(n * d.chunk_rows);
      for (std::uint64_t k = 0; k < n; ++k) {
        const ChunkEntry* e = k < (*chunks)[i].size() ? &(*chunks)[i][k] : nullptr;
        if (!e || e->size == 0) throw FileError(d.path + ": chunk " + std::to_string(k) + " is not in the chunk map");
        bytes.resize(e->size);
        if (::pread(fd, bytes.data(), e->size, static_cast<off_t>(e->address)) != static_cast<ssize_t>(e->size))
          throw FileError(damaged.string() + ": dataset " + d.path + ": chunk " + std::to_string(k) +
                          " lies past the end of the file (cut short)");
        ds.write_raw_chunk(k, static_cast<std::uint32_t>(e->filter_mask), bytes);
      }
      if (d.table != ChunkTable::fixed) ds.resize(rows);
    }
    f.close();
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
  // Every value against its checksum, and a chunk map of the rebuilt file ending at `lengths`.
  {
    RunFileReader check(to);
    if (!(check.lengths() == lengths)) throw FileError(to.string() + ": rebuilt with other table lengths");
    read_all(check);
  }
  RunFileWriter w = RunFileWriter::open_append(to);
  w.truncate_to(lengths);
  w.close();
}

}  // namespace

int command_repair(const std::string& dir_name, std::ostream& out) {
  const fs::path dir(dir_name);
  RunLock lock(dir, "repair", /*create=*/false);
  const fs::path file = dir / "run.h5";
  std::error_code ec;
  if (!fs::exists(file, ec)) throw FileError(file.string() + ": no run here (no run.h5)");

  // The checkpoints that can be repaired back to: valid ones, newest first.
  const std::vector<CheckpointEntry> entries = CheckpointStore(dir, 1).list();
  struct Target {
    CheckpointEntry entry;
    CheckpointData data;
  };
  std::vector<Target> targets;
  for (const CheckpointEntry& e : entries) {
    try {
      targets.push_back({e, read_checkpoint_file(e.path)});
    } catch (const FileError&) {
    }
  }
  if (targets.empty())
    throw FileError(dir.string() + ": no valid checkpoint to repair back to (" +
                    (entries.empty() ? "checkpoints/ is empty or missing" : "every checkpoint is damaged") +
                    "): not repaired");

  // Nothing to do when the run file opens and holds the newest valid checkpoint's rows intact.
  try {
    RunFileReader r(file);
    r.restrict_to(targets.front().data.run_lengths);
    read_all(r);
    out << "shearcell: " << file.string() << " holds every row up to its newest valid checkpoint "
        << targets.front().entry.path.filename().string() << ": nothing to repair (`shearcell resume " << dir_name
        << "` goes on)\n";
    return 0;
  } catch (const FileError&) {
  }

  const std::optional<ChunkMap> map = read_chunk_map(chunk_map_path(file));
  std::string last_reason;
  const fs::path tmp = dir / "run.h5.repair";
  const auto discard = [&] {
    fs::remove(tmp, ec);
    fs::remove(journal_of(tmp), ec);
    fs::remove(chunk_map_path(tmp), ec);
  };
  for (std::size_t k = 0; k < targets.size(); ++k) {
    const Target& t = targets[k];
    discard();
    const RunLengths kept = t.data.run_lengths;
    try {
      // From the chunks the map places at the checkpoint's flush (what survives a cut end), or,
      // for a run file without a map, from what the damaged file itself can still index.
      if (map) {
        copy_mapped_chunks(file, *map, kept, t.data.t, tmp);
      } else {
        RunFileReader r = RunFileReader::salvage(file);
        r.restrict_to(kept);
        copy_prefix(r, tmp, t.data.t);
      }
      if (RunFileReader(tmp).header().config != t.data.config)
        throw FileError(file.string() + ": holds another run's configuration than " + t.entry.path.filename().string());
    } catch (const FileError& e) {
      last_reason = e.what();
      discard();
      continue;
    }
    // The damaged file and the checkpoints after this one stay, under names nothing reads.
    const fs::path damaged = free_name(file, "damaged");
    fs::rename(file, damaged, ec);
    if (ec) throw FileError("cannot rename " + file.string() + " to " + damaged.string() + ": " + ec.message());
    if (fs::exists(journal_of(file), ec)) fs::rename(journal_of(file), journal_of(damaged), ec);
    if (fs::exists(chunk_map_path(file), ec)) fs::rename(chunk_map_path(file), chunk_map_path(damaged), ec);
    fs::rename(tmp, file, ec);
    if (ec) throw FileError("cannot rename " + tmp.string() + " to " + file.string() + ": " + ec.message());
    fs::rename(chunk_map_path(tmp), chunk_map_path(file), ec);
    for (const CheckpointEntry& e : entries) {
      if (e.seq <= t.entry.seq) continue;
      fs::rename(e.path, fs::path(e.path.string() + ".after-repair"), ec);
    }
    h5::sync_path(dir);
    h5::sync_path(dir / "checkpoints");
    std::ostringstream m;
    m << "shearcell: repaired " << file.string() << " back to checkpoint " << t.entry.path.filename().string()
      << " (t = " << t.data.t << " s, " << kept.walls << " wall records)";
    m << "; `shearcell resume " << dir_name << "` recomputes the rest; the damaged file is kept as "
      << damaged.filename().string() << "\n";
    out << m.str();
    return 0;
  }
  throw FileError(file.string() + ": cannot be repaired back to any of its " + std::to_string(targets.size()) +
                  " valid checkpoints (" + last_reason + ")");
}

}  // namespace shearcell
