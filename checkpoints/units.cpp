#include "checkpoints/units.hpp"

#include "core/error.hpp"
#include "core/json.hpp"

namespace shearcell::h5units {

bool is_reserved_attribute(const std::string& name) {
  return name == "units" || name == "attribute_units" || name == "CLASS" || name == "NAME" ||
         name == "REFERENCE_LIST" || name == "DIMENSION_LIST" || name == "DIMENSION_LABELS";
}

void describe_attributes(h5::Object& obj, const Lookup& lookup) {
  Json units = Json::object();
  bool any = false;
  for (const std::string& name : obj.attr_names()) {
    if (is_reserved_attribute(name)) continue;
    const std::optional<std::string> u = lookup(obj.path(), name, true);
    if (!u) throw StateError(obj.where() + ": attribute " + name + " has no units (its writer must give them)");
    units[name] = *u;
    any = true;
  }
  if (any) obj.set_attr("attribute_units", json_text(units));
}

namespace {

void describe_group(h5::Group& g, const Lookup& lookup) {
  describe_attributes(g, lookup);
  for (const std::string& child : g.children()) {
    if (g.is_group(child)) {
      h5::Group sub = g.open_group(child);
      describe_group(sub, lookup);
      continue;
    }
    h5::Dataset ds = g.open_dataset(child);
    if (!ds.has_attr("units")) {
      const std::optional<std::string> u = lookup(g.path(), child, false);
      if (!u) throw StateError(ds.where() + ": has no units (its writer must give them)");
      ds.set_attr("units", *u);
    }
    describe_attributes(ds, lookup);
  }
}

}  // namespace

void describe_file(h5::File& file, const Lookup& lookup) { describe_group(file.root(), lookup); }

}  // namespace shearcell::h5units
