#pragma once
// Units of what an HDF5 file of the project holds (docs/run-file.md, "Storage details"). Every dataset
// carries a string attribute `units`; the attributes of a group or dataset have theirs in one
// string attribute `attribute_units`: a JSON object from each attribute's name to its units
// (HDF5 attributes cannot have attributes). Spelling: `s`, `<d>`, `<d>/s`, `rad`, `rad/s`,
// `rho_s <d>^2/s^2`, ..., `1` (dimensionless), `count`, `id`, `enum`, `text` (a string).
#include <functional>
#include <optional>
#include <string>

#include "checkpoints/h5.hpp"

namespace shearcell::h5units {

// What a file's writer knows of its units: for an attribute (`attribute`) or a dataset of the
// object at `path` (e.g. "/fit", "/fit/x") named `name`, the units or nothing.
using Lookup = std::function<std::optional<std::string>(const std::string& path, const std::string& name, bool attribute)>;

// Writes `attribute_units` on `obj` for each of its attributes (those HDF5 reserves for dimension
// scales and `units` itself excepted). StateError naming the attribute when `lookup` has no units
// for it: a writer that adds an attribute says what it is in.
void describe_attributes(h5::Object& obj, const Lookup& lookup);

// The whole file: every dataset without a `units` attribute gets it from `lookup` (StateError when
// it has none), and every group's and dataset's attributes are described.
void describe_file(h5::File& file, const Lookup& lookup);

// The attributes not described: `units`, `attribute_units` and the dimension scales' own.
bool is_reserved_attribute(const std::string& name);

}  // namespace shearcell::h5units
