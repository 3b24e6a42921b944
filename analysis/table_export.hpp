#pragma once
// `shearcell-analyze export`: any numeric dataset or group of a run or result file as CSV (the
// snapshots for visualisation tools: particle_export.hpp; the walls: wall_surfaces.hpp).
//  * A dataset: one column (1-D) or one column per trailing index (2-D [rows, k]: name[0] ...).
//  * A group: every child dataset whose length equals the most common length among them, as
//    columns in name order (others are left out). Rows are read in chunks: bounded memory.
//  * Values are printed as the shortest decimal that reads back to the same double (shortest_text,
//    core/text.hpp: 0.0027, an integer as an integer). The header row holds the names.
// It writes a temporary of its own beside OUT and renames it onto OUT (OutputFile); with
// `replace` an existing OUT is replaced (--force, after check_output).
#include <cstdint>
#include <string>

namespace shearcell::analysis {

struct ExportInfo {
  std::uint64_t rows = 0;
  std::size_t columns = 0;
};

ExportInfo export_csv(const std::string& file, const std::string& path, const std::string& out, bool replace);

}  // namespace shearcell::analysis
