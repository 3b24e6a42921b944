#pragma once
// An analysis result file (HDF5). Written to a temporary of its own beside FILE (OutputFile:
// FILE.tmp-XXXXXX) and renamed onto FILE by commit(), so a half-written result never looks valid
// and nothing but FILE (and, with `replace`, only a FILE check_output allowed) is ever replaced;
// a writer destroyed without commit() removes its temporary.
// Root attributes: format = "shearcell-analysis", result_format_version = 1, program_version,
// subcommand, command_line. /provenance: input_files (one per line), datasets input_log_length,
// input_t_start, input_t_end, and input_program_versions; /parameters: one attribute per option.
// Units on everything (checkpoints/units.hpp): every dataset's `units`, every object's
// `attribute_units`.
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "checkpoints/h5.hpp"
#include "checkpoints/output_guard.hpp"

namespace shearcell::analysis {

inline constexpr int result_format_version = 1;

class RunInput;

class ResultWriter {
 public:
  // `replace`: FILE may exist (--force, after check_output).
  ResultWriter(const std::filesystem::path& out, const std::string& subcommand, const std::string& command_line,
               bool replace);
  ~ResultWriter();
  ResultWriter(const ResultWriter&) = delete;
  ResultWriter& operator=(const ResultWriter&) = delete;

  h5::Group& root() { return file_.root(); }
  h5::Group group(const std::string& name) { return file_.root().require_group(name); }
  void provenance(const std::vector<const RunInput*>& inputs);
  h5::Group& parameters() { return *parameters_; }
  // The units of attribute `name` of the object at `path` where they depend on the analysis (a
  // fit's coefficients); the others come from analysis/result_units.hpp's table. commit() writes
  // every object's `attribute_units` and every dataset's missing `units` (docs/analysis.md).
  void attribute_units(const std::string& path, const std::string& name, std::string units);

  // Flush, close and rename the temporary onto FILE.
  void commit();

 private:
  OutputFile output_;
  h5::File file_;
  std::optional<h5::Group> parameters_;
  std::map<std::pair<std::string, std::string>, std::string> attribute_units_;
  bool committed_ = false;
};

}  // namespace shearcell::analysis
