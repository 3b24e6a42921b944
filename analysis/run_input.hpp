#pragma once
// A run file opened for analysis: the reader, its header and lengths, the cell geometry, and
// the wall log streamed in bounded-memory chunks over a time range. Every problem with an input
// file (missing, not HDF5, truncated, foreign, unknown format version) is an InputError
// (exit status 2): for shearcell-analyze a bad run file is bad input.
#include <cstdint>
#include <memory>
#include <string>

#include "analysis/cell_geometry.hpp"
#include "checkpoints/h5.hpp"
#include "checkpoints/run_file.hpp"
#include "core/error.hpp"

namespace shearcell::analysis {

class RunInput {
 public:
  explicit RunInput(const std::string& path);

  const std::string& path() const { return path_; }
  const RunFileReader& reader() const { return *reader_; }
  const RunHeader& header() const { return header_; }
  const RunLengths& lengths() const { return lengths_; }
  CellGeometry cell() const;

  // Checks [t_from, t_to) against the simulated span [t_start, t_end] of the run.
  void check_range(double t_from, double t_to) const;

  // Calls f(record) for every wall-log record with t in [t_from, t_to), in file order, reading
  // `chunk` records at a time.
  template <class F>
  void for_each_wall(double t_from, double t_to, F&& f, std::uint64_t chunk = std::uint64_t{1} << 20) const {
    try {
      const std::uint64_t i0 = reader_->wall_lower_bound(t_from);
      const std::uint64_t i1 = reader_->wall_lower_bound(t_to);
      WallLogCursor cursor = reader_->walls(chunk, i0, i1);
      WallColumns cols;
      while (cursor.next(cols))
        for (std::size_t i = 0; i < cols.size(); ++i) f(cols[i]);
    } catch (const h5::ChecksumError&) {
      throw;  // damage on disk is a file error (exit 4), not bad input
    } catch (const FileError& e) {
      throw InputError(e.what());
    }
  }

  // The value of `section.key` in the run's configuration text ("" when absent).
  std::string config_value(const std::string& dotted_key) const;

 private:
  std::string path_;
  std::unique_ptr<RunFileReader> reader_;
  RunHeader header_;
  RunLengths lengths_;
};

}  // namespace shearcell::analysis
