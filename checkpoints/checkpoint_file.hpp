#pragma once
// Checkpoint files DIR/checkpoints/ckpt-<seq>.h5 (docs/checkpoints.md): a generic payload of named
// arrays and strings, written to a .tmp file, fsynced and renamed atomically; each carries a
// format version and a checksum over its payload, verified on read, so a truncated or corrupted
// checkpoint is detected and an older one used instead.
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "checkpoints/run_file.hpp"

namespace shearcell {

inline constexpr int checkpoint_format_version = 1;

// Everything a checkpoint holds. Names of arrays and strings: non-empty, without '/'.
struct CheckpointData {
  double t = 0;              // simulated time of the checkpoint, s
  std::string config;        // the resolved configuration (INI text)
  RunLengths run_lengths;    // run-file table lengths at the checkpoint
  std::map<std::string, std::vector<double>> f64;
  std::map<std::string, std::vector<std::int64_t>> i64;
  std::map<std::string, std::vector<std::uint64_t>> u64;
  std::map<std::string, std::string> strings;
  bool operator==(const CheckpointData&) const = default;
};

// 64-bit FNV-1a over every stored value, in a fixed order (docs/checkpoints.md).
std::uint64_t checkpoint_checksum(const CheckpointData& data);

// Writes `data` to `path` as it stands (no temporary file; CheckpointStore::save is the safe way).
void write_checkpoint_file(const std::filesystem::path& path, const CheckpointData& data);
// Reads and verifies (format version, checksum); FileError with one line on any problem.
CheckpointData read_checkpoint_file(const std::filesystem::path& path);

struct CheckpointEntry {
  std::uint64_t seq = 0;
  std::filesystem::path path;
};

struct SkippedCheckpoint {
  std::filesystem::path path;
  std::string reason;  // the FileError message
};

struct LoadedCheckpoint {
  CheckpointEntry entry;
  CheckpointData data;
  std::vector<SkippedCheckpoint> skipped;  // newer checkpoints that could not be used, newest first
};

// The checkpoints of one run directory.
class CheckpointStore {
 public:
  // Checkpoints live in run_dir/checkpoints; `keep` = how many of the newest save() leaves (>= 1).
  explicit CheckpointStore(const std::filesystem::path& run_dir, int keep = 3);

  const std::filesystem::path& dir() const { return dir_; }
  int keep() const { return keep_; }

  // Complete checkpoint files (ckpt-<seq>.h5; leftover .tmp files are not), newest first.
  std::vector<CheckpointEntry> list() const;
  // Writes ckpt-<newest seq + 1>.h5: to .tmp, fsync, rename, fsync the directory; then removes
  // leftover .tmp files and all but the newest `keep` checkpoints.
  CheckpointEntry save(const CheckpointData& data);
  // The newest checkpoint that reads and verifies; FileError when there is none.
  LoadedCheckpoint load_newest_valid() const;

 private:
  std::filesystem::path dir_;
  int keep_;
};

}  // namespace shearcell
