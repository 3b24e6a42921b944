#pragma once
// `shearcell-analyze export`: any numeric dataset or group of a run or result file as CSV, and an
// XDMF description of a run's /snapshots so ParaView opens them.
//  * A dataset: one column (1-D) or one column per trailing index (2-D [rows, k]: name[0] ...).
//  * A group: every child dataset whose length equals the most common length among them, as
//    columns in name order (others are left out). Rows are read in chunks: bounded memory.
//  * Values are printed with %.17g (integers print as integers). The header row holds the names.
//  * XDMF: one temporal collection, one Polyvertex grid per snapshot referencing /snapshots/r
//    (geometry), d, v and w (attributes) of the run file by hyperslab; nothing is copied.
// Both write a temporary of their own beside OUT and rename it onto OUT (OutputFile); with
// `replace` an existing OUT is replaced (--force, after check_output).
#include <cstdint>
#include <string>

namespace shearcell::analysis {

struct ExportInfo {
  std::uint64_t rows = 0;
  std::size_t columns = 0;
};

ExportInfo export_csv(const std::string& file, const std::string& path, const std::string& out, bool replace);
void export_xdmf(const std::string& run_file, const std::string& out, bool replace);

}  // namespace shearcell::analysis
