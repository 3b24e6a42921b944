#include "analysis/result_writer.hpp"

#include "analysis/result_units.hpp"
#include "analysis/run_input.hpp"
#include "checkpoints/units.hpp"
#include "core/error.hpp"

namespace shearcell::analysis {

ResultWriter::ResultWriter(const std::filesystem::path& out, const std::string& subcommand,
                           const std::string& command_line, bool replace)
    : output_(out, replace),
      file_(h5::File::create(output_.temporary())),
      parameters_(file_.root().require_group("parameters")) {
  auto& r = file_.root();
  r.set_attr("format", "shearcell-analysis");
  r.set_attr("result_format_version", result_format_version);
  r.set_attr("program_version", SHEARCELL_VERSION);
  r.set_attr("subcommand", subcommand);
  r.set_attr("command_line", command_line);
}

ResultWriter::~ResultWriter() {
  if (committed_) return;
  try {
    parameters_.reset();
    file_.close();
  } catch (...) {
  }
  // output_ removes the temporary.
}

void ResultWriter::provenance(const std::vector<const RunInput*>& inputs) {
  h5::Group g = file_.root().require_group("provenance");
  std::string files, versions;
  std::vector<std::uint64_t> lengths;
  std::vector<double> t_start, t_end;
  for (const RunInput* in : inputs) {
    if (!files.empty()) {
      files.push_back('\n');
      versions.push_back('\n');
    }
    files.append(std::filesystem::absolute(in->path()).string());
    versions.append(in->header().program_version);
    lengths.push_back(in->lengths().walls);
    t_start.push_back(in->header().t_start);
    t_end.push_back(in->header().t_end);
  }
  g.set_attr("input_files", files);
  g.set_attr("input_program_versions", versions);
  g.write_dataset<std::uint64_t>("input_log_length", lengths);
  g.write_dataset<double>("input_t_start", t_start);
  g.write_dataset<double>("input_t_end", t_end);
}

void ResultWriter::attribute_units(const std::string& path, const std::string& name, std::string units) {
  attribute_units_[{path, name}] = std::move(units);
}

void ResultWriter::commit() {
  parameters_.reset();
  h5units::describe_file(file_, [this](const std::string& path, const std::string& name, bool attribute) {
    if (attribute)
      if (auto it = attribute_units_.find({path, name}); it != attribute_units_.end()) return std::optional(it->second);
    return result_units(path, name, attribute);
  });
  file_.flush_and_sync();
  file_.close();
  output_.commit();
  committed_ = true;
}

}  // namespace shearcell::analysis
