#pragma once
// The units of an analysis result's datasets and attributes by name (docs/analysis.md, "Result
// files"): one table for every name that means one quantity wherever it appears. Names whose
// units depend on the run of the analysis (a fit's x and y, a sensor's bounds) are given where
// they are written (ResultWriter::attribute_units, a dataset's own `units`).
#include <optional>
#include <string>

namespace shearcell::analysis {

// Units of the attribute (`attribute`) or dataset `name` of the object or group at `path`.
std::optional<std::string> result_units(const std::string& path, const std::string& name, bool attribute);

}  // namespace shearcell::analysis
