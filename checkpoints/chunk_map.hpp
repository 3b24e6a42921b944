#pragma once
// The chunk map FILE.chunks beside a run file: where each chunk of each dataset lay at each flush
// (docs/checkpoints.md, "Repairing a damaged run file"). A run file cut short at its end loses its
// newest metadata, and with it the index of chunks that are still intact; the map, appended and
// synced after every flush (before a checkpoint claims it), keeps those addresses, so that
// `shearcell repair` can rebuild the file from its surviving chunks as of any checkpoint.
//
// Format: records, each "SHCMAP01" | u64 body bytes | body | u64 FNV-1a of the body | "SHCMEND1",
// all integers little-endian. The first record's body is the schema (u64 count, then per dataset:
// u64 path length, path, u64 rows per chunk, u64 table, u64 rows of a fixed dataset); every other
// body is a flush: the five table lengths (walls, series, controller, profiles, snapshots), u64
// count, then per chunk u64 dataset, chunk, address, size, filter mask. A record torn by a kill
// fails its checksum and ends the map.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "checkpoints/run_file.hpp"

namespace shearcell {

// The table whose length a dataset has: a growing table, or `fixed` (written once at creation).
enum class ChunkTable : std::uint64_t { walls = 0, series = 1, controller = 2, profiles = 3, snapshots = 4, fixed = 5 };

struct ChunkMapDataset {
  std::string path;
  std::uint64_t chunk_rows = 0;
  ChunkTable table = ChunkTable::fixed;
  std::uint64_t fixed_rows = 0;
};

struct ChunkEntry {
  std::uint64_t dataset = 0, chunk = 0, address = 0, size = 0, filter_mask = 0;
};

struct ChunkFlush {
  RunLengths lengths;
  std::vector<ChunkEntry> entries;
  std::uint64_t end = 0;  // byte offset just after this record in the file
};

struct ChunkMap {
  std::vector<ChunkMapDataset> datasets;
  std::vector<ChunkFlush> flushes;  // complete, in file order
};

std::filesystem::path chunk_map_path(const std::filesystem::path& run_file);

// The complete records of the map; nothing if it is missing or its schema is unreadable.
std::optional<ChunkMap> read_chunk_map(const std::filesystem::path& path);

// Rows of each table of `l` (fixed: the dataset's own rows).
std::uint64_t rows_of(const ChunkMapDataset& d, const RunLengths& l);

// For the flush whose lengths are `l` (the last such): the newest location of every chunk of
// every dataset up to it, indexed [dataset][chunk]; nothing if no flush has those lengths.
std::optional<std::vector<std::vector<ChunkEntry>>> chunks_at(const ChunkMap& map, const RunLengths& l);

// Appends records (the run file's writer owns one).
class ChunkMapWriter {
 public:
  ChunkMapWriter() = default;
  // A new map (replacing any) holding `schema`.
  static ChunkMapWriter create(const std::filesystem::path& path, const std::vector<ChunkMapDataset>& schema);
  // An existing map, cut after byte `end` (the end of the record to continue from).
  static ChunkMapWriter reopen(const std::filesystem::path& path, std::uint64_t end);
  ChunkMapWriter(ChunkMapWriter&&) noexcept;
  ChunkMapWriter& operator=(ChunkMapWriter&&) noexcept;
  ~ChunkMapWriter();

  bool is_open() const { return fd_ >= 0; }
  // Appends one flush record and syncs it; FileError on a failed write (the map then ends at the
  // previous record, which is all a repair needs to know).
  void append(const RunLengths& lengths, const std::vector<ChunkEntry>& entries);
  // The map follows its run file's new name (RunFileWriter::rename).
  void renamed(const std::filesystem::path& to) { path_ = to; }

 private:
  void write_record(const std::vector<unsigned char>& body);
  std::filesystem::path path_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

}  // namespace shearcell
