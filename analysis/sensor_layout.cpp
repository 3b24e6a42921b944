#include "analysis/sensor_layout.hpp"

#include <algorithm>
#include <charconv>
#include <sstream>

#include "analysis/format.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

namespace shearcell::analysis {

namespace {


const char* const valid_forms = "square:D_S (side in <d>), sector:M, ring:K or wall";

double parse_double(std::string_view text, std::string_view spec) {
  double v = 0.0;
  const auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || p != text.data() + text.size())
    throw InputError("--sensors = " + shown_quoted(spec) + ": " + shown_quoted(text) + " is not a number; expected " +
                     valid_forms);
  return v;
}

int parse_int(std::string_view text, std::string_view spec) {
  long v = 0;
  const auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || p != text.data() + text.size() || v > 1000000000L || v < -1000000000L)
    throw InputError("--sensors = " + shown_quoted(spec) + ": " + shown_quoted(text) + " is not an integer; expected " +
                     valid_forms);
  return static_cast<int>(v);
}

void check_cell(const CellGeometry& cell, Wall wall) {
  if (!(cell.r_inner >= 0.0) || !(cell.r_outer > cell.r_inner))
    throw InputError("cell radii R_i = " + fmt(cell.r_inner) + ", R_o = " + fmt(cell.r_outer) +
                     ": need 0 <= R_i < R_o for sensors");
  if ((wall == Wall::inner || wall == Wall::outer) && !(cell.height > 0.0))
    throw InputError("cell height = " + fmt(cell.height) + ": side-wall sensors need H > 0");
}

}  // namespace

SensorLayout::SensorLayout(SensorKind kind, bool horizontal, const CellGeometry& cell)
    : kind_(kind),
      horizontal_(horizontal),
      ri2_(cell.r_inner * cell.r_inner),
      ro2_(cell.r_outer * cell.r_outer) {}

double SensorLayout::total_area() const {
  double a = 0.0;
  for (const auto& s : shapes_) a += s.area;
  return a;
}

SensorLayout SensorLayout::parse(std::string_view spec, const CellGeometry& cell, Wall wall) {
  const auto colon = spec.find(':');
  const std::string_view name = spec.substr(0, colon);
  const std::string_view arg = colon == std::string_view::npos ? std::string_view{} : spec.substr(colon + 1);
  if (name == "wall" && colon == std::string_view::npos) return whole_wall(cell, wall);
  if (colon != std::string_view::npos && !arg.empty()) {
    if (name == "square") return square(parse_double(arg, spec), cell, wall);
    if (name == "sector") return sectors(parse_int(arg, spec), cell, wall);
    if (name == "ring") return rings(parse_int(arg, spec), cell, wall);
  }
  throw InputError("--sensors = " + shown_quoted(spec) + ": unknown layout; expected " + valid_forms);
}

SensorLayout SensorLayout::square(double side, const CellGeometry& cell, Wall wall) {
  check_cell(cell, wall);
  const bool horizontal = wall == Wall::top || wall == Wall::bottom;
  if (!horizontal)
    throw InputError("--sensors = square:" + fmt(side) + " on the " + to_string(wall) +
                     " wall: square sensors are defined on the top and bottom walls only; use "
                     "sector:M, ring:K or wall");
  if (!std::isfinite(side) || !(side > 0.0))
    throw InputError("--sensors = square:" + fmt(side) + ": the side must be > 0 (in <d>)");
  SensorLayout l(SensorKind::square, true, cell);
  l.spec_ = "square:" + fmt(side);
  l.side_ = side;
  const double ro = cell.r_outer;
  const auto reach = static_cast<std::int64_t>(std::ceil(ro / side)) + 1;
  l.i_min_ = -reach;
  l.n_cells_ = 2 * reach;
  l.table_.assign(static_cast<std::size_t>(l.n_cells_ * l.n_cells_), -1);
  // Row-major in (i, j) so sensor numbers run along x first, then z.
  for (std::int64_t i = l.i_min_; i < l.i_min_ + l.n_cells_; ++i) {
    for (std::int64_t j = l.i_min_; j < l.i_min_ + l.n_cells_; ++j) {
      const double x0 = static_cast<double>(i) * side, x1 = static_cast<double>(i + 1) * side;
      const double z0 = static_cast<double>(j) * side, z1 = static_cast<double>(j + 1) * side;
      // Farthest point of the square from the axis is a corner; nearest is the clamp of 0.
      const double fx = std::max(std::abs(x0), std::abs(x1)), fz = std::max(std::abs(z0), std::abs(z1));
      const double nx = std::clamp(0.0, x0, x1), nz = std::clamp(0.0, z0, z1);
      const double far2 = fx * fx + fz * fz, near2 = nx * nx + nz * nz;
      if (near2 >= l.ri2_ && far2 <= l.ro2_) {
        l.table_[static_cast<std::size_t>((i - l.i_min_) * l.n_cells_ + (j - l.i_min_))] = l.size();
        l.shapes_.push_back({x0, x1, z0, z1, side * side});
      }
    }
  }
  if (l.shapes_.empty())
    throw InputError("--sensors = square:" + fmt(side) + ": no square of that side fits wholly inside "
                     "the annulus R_i = " + fmt(cell.r_inner) + " .. R_o = " + fmt(cell.r_outer) +
                     " (sensor larger than the cell)");
  return l;
}

SensorLayout SensorLayout::sectors(int m, const CellGeometry& cell, Wall wall) {
  check_cell(cell, wall);
  if (m < 1 || m > 1000000)
    throw InputError("--sensors = sector:" + std::to_string(m) + ": M must be in [1, 1000000]");
  const bool horizontal = wall == Wall::top || wall == Wall::bottom;
  SensorLayout l(SensorKind::sector, horizontal, cell);
  l.spec_ = "sector:" + std::to_string(m);
  l.angular_ = AngularGrid(m);
  WallSelection sel{wall, true};
  const double a = sel.surface_area(cell) / m;
  const double b0 = horizontal ? cell.r_inner : 0.0, b1 = horizontal ? cell.r_outer : cell.height;
  // The last sector ends at 2 pi (see AngularGrid: edge(m) may round below 2 pi).
  for (int k = 0; k < m; ++k) l.shapes_.push_back({l.angular_.edge(k), k + 1 == m ? two_pi : l.angular_.edge(k + 1), b0, b1, a});
  return l;
}

SensorLayout SensorLayout::rings(int k, const CellGeometry& cell, Wall wall) {
  check_cell(cell, wall);
  if (k < 1 || k > 1000000)
    throw InputError("--sensors = ring:" + std::to_string(k) + ": K must be in [1, 1000000]");
  const bool horizontal = wall == Wall::top || wall == Wall::bottom;
  SensorLayout l(SensorKind::ring, horizontal, cell);
  l.spec_ = "ring:" + std::to_string(k);
  l.n_rings_ = k;
  l.lo_ = horizontal ? cell.r_inner : 0.0;
  l.hi_ = horizontal ? cell.r_outer : cell.height;
  l.width_ = (l.hi_ - l.lo_) / k;
  l.ring_edges_.resize(k + 1);
  for (int i = 0; i <= k; ++i) l.ring_edges_[i] = l.lo_ + (l.hi_ - l.lo_) * i / k;
  l.ring_edges_[k] = l.hi_;
  const double radius = wall == Wall::inner ? cell.r_inner : cell.r_outer;
  for (int i = 0; i < k; ++i) {
    const double a0 = l.ring_edges_[i], a1 = l.ring_edges_[i + 1];
    const double area = horizontal ? units::pi * (a1 * a1 - a0 * a0) : 2.0 * units::pi * radius * (a1 - a0);
    l.shapes_.push_back({a0, a1, 0.0, 0.0, area});
  }
  return l;
}

SensorLayout SensorLayout::whole_wall(const CellGeometry& cell, Wall wall) {
  check_cell(cell, wall);
  const bool horizontal = wall == Wall::top || wall == Wall::bottom;
  SensorLayout l(SensorKind::wall, horizontal, cell);
  l.spec_ = "wall";
  l.lo_ = horizontal ? cell.r_inner : 0.0;
  l.hi_ = horizontal ? cell.r_outer : cell.height;
  WallSelection sel{wall, true};
  l.shapes_.push_back({l.lo_, l.hi_, 0.0, 0.0, sel.surface_area(cell)});
  return l;
}

bool SensorLayout::contains(int s, double x, double y, double z) const {
  const SensorShape& b = shapes_[s];
  const double rho = std::sqrt(x * x + z * z);
  switch (kind_) {
    case SensorKind::square: return x >= b.a0 && x < b.a1 && z >= b.b0 && z < b.b1;
    case SensorKind::sector: {
      const double th = angle_of(x, z);
      const bool radial = !horizontal_ || (x * x + z * z >= ri2_ && x * x + z * z <= ro2_);
      return radial && th >= b.a0 && th < b.a1;
    }
    case SensorKind::ring: {
      const double v = horizontal_ ? rho : y;
      const bool last = s == size() - 1;
      return v >= b.a0 && (v < b.a1 || (last && v <= b.a1));
    }
    case SensorKind::wall:
      if (horizontal_) return x * x + z * z >= ri2_ && x * x + z * z <= ro2_;
      return y >= b.a0 && y <= b.a1;
  }
  return false;
}

}  // namespace shearcell::analysis
