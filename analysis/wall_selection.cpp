#include "analysis/wall_selection.hpp"

#include "core/error.hpp"
#include "core/text.hpp"

namespace shearcell::analysis {

double WallSelection::surface_area(const CellGeometry& cell) const {
  switch (wall) {
    case Wall::top:
    case Wall::bottom: return cell.base_area();
    case Wall::inner: return 2.0 * units::pi * cell.r_inner * cell.height;
    case Wall::outer: return 2.0 * units::pi * cell.r_outer * cell.height;
  }
  return 0.0;
}

Wall parse_wall(std::string_view name) {
  if (name == "top") return Wall::top;
  if (name == "bottom") return Wall::bottom;
  if (name == "inner") return Wall::inner;
  if (name == "outer") return Wall::outer;
  throw InputError("--wall = " + shown_quoted(name) + ": must be one of top, bottom, inner, outer");
}

bool parse_glued(std::string_view name) {
  if (name == "include") return true;
  if (name == "exclude") return false;
  throw InputError("--glued = " + shown_quoted(name) + ": must be include or exclude");
}

std::string to_string(Wall wall) {
  switch (wall) {
    case Wall::top: return "top";
    case Wall::bottom: return "bottom";
    case Wall::inner: return "inner";
    case Wall::outer: return "outer";
  }
  return "?";
}

}  // namespace shearcell::analysis
