#pragma once
// Which wall's collisions a stress analysis uses, and whether the top wall's impulses through
// glued particles count (docs/analysis.md).
#include <string>
#include <string_view>

#include "analysis/cell_geometry.hpp"

namespace shearcell::analysis {

enum class Wall : int { top = 0, bottom = 1, inner = 2, outer = 3 };

struct WallSelection {
  Wall wall = Wall::bottom;
  bool include_glued = true;  // only meaningful for the top wall

  template <class R>
  bool accepts(const R& r) const {
    return static_cast<int>(r.wall) == static_cast<int>(wall) && (include_glued || r.glued == 0);
  }
  // Top and bottom are horizontal planes (sensors in x, z); inner and outer are cylinders.
  bool horizontal() const { return wall == Wall::top || wall == Wall::bottom; }
  // Area of the whole wall: A_base for top/bottom, 2 pi R H for a side wall.
  double surface_area(const CellGeometry& cell) const;
};

// "top", "bottom", "inner", "outer"; anything else is an InputError naming the valid values.
Wall parse_wall(std::string_view name);
// "include" or "exclude" -> include_glued.
bool parse_glued(std::string_view name);
std::string to_string(Wall wall);

}  // namespace shearcell::analysis
