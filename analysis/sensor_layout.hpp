#pragma once
// Stress sensors on one wall (docs/analysis.md, "Sensors"), written `square:D_S`, `sector:M`, `ring:K`, `wall`.
//
// Horizontal walls (top, bottom) use the contact point's (x, z) only, so sensors on a moving
// bottom wall move with it:
//   square:D_S  squares [i D_S, (i+1) D_S) x [j D_S, (j+1) D_S) (corners on integer multiples of
//               D_S), keeping only squares wholly inside the closed annulus R_i <= rho <= R_o;
//   sector:M    theta = atan2(z, x) in [0, 2 pi), sector k = [2 pi k/M, 2 pi (k+1)/M), R_i..R_o;
//   ring:K      K rings of equal width: [R_i + k w, R_i + (k+1) w), the last one closed at R_o;
//   wall        the whole closed annulus.
// Side walls (inner, outer) are cylinders of radius R and height H (fixed in space, [0, H]):
//   sector:M    by theta as above (area 2 pi R H / M); ring:K  K equal bands in y; wall.
//   Square sensors are defined on the horizontal walls only.
// Intervals are half-open (the last ring/band closed), so every point counts at most once.
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "analysis/angular_grid.hpp"
#include "analysis/cell_geometry.hpp"
#include "analysis/wall_selection.hpp"

namespace shearcell::analysis {

enum class SensorKind { square, sector, ring, wall };

// The bounds of one sensor, by kind: square x in [a0, a1), z in [b0, b1); sector theta in
// [a0, a1), rho (horizontal) in [b0, b1]; ring rho (horizontal) or y (side) in [a0, a1) (closed
// at the outermost); wall rho or y in [a0, a1].
struct SensorShape {
  double a0, a1, b0, b1;
  double area;  // <d>^2
};

class SensorLayout {
 public:
  // Parses "square:1.09", "sector:64", "ring:4", "wall". InputError on an unknown form, a
  // non-positive or non-finite size, or a layout with no sensor inside the wall.
  static SensorLayout parse(std::string_view spec, const CellGeometry& cell, Wall wall);
  static SensorLayout square(double side, const CellGeometry& cell, Wall wall);
  static SensorLayout sectors(int m, const CellGeometry& cell, Wall wall);
  static SensorLayout rings(int k, const CellGeometry& cell, Wall wall);
  static SensorLayout whole_wall(const CellGeometry& cell, Wall wall);

  SensorKind kind() const { return kind_; }
  bool horizontal() const { return horizontal_; }
  int size() const { return static_cast<int>(shapes_.size()); }
  double area(int s) const { return shapes_[s].area; }
  const SensorShape& shape(int s) const { return shapes_[s]; }
  const std::vector<SensorShape>& shapes() const { return shapes_; }
  std::string spec() const { return spec_; }
  // Sum of the sensor areas (A_base for sector/ring/wall on a horizontal wall).
  double total_area() const;

  // The fast path: sensor of a contact point, or -1 when it lies on no sensor.
  int index(double x, double y, double z) const {
    switch (kind_) {
      case SensorKind::square: return square_index(x, z);
      case SensorKind::sector: {
        if (horizontal_ && !in_annulus(x, z)) return -1;
        return angular_.index_xz(x, z);
      }
      case SensorKind::ring: return ring_index(horizontal_ ? std::sqrt(x * x + z * z) : y);
      case SensorKind::wall:
        if (horizontal_) return in_annulus(x, z) ? 0 : -1;
        return (y >= lo_ && y <= hi_) ? 0 : -1;
    }
    return -1;
  }
  // The reference: does sensor s contain the point? A plain test against the sensor's bounds.
  bool contains(int s, double x, double y, double z) const;

 private:
  SensorLayout(SensorKind kind, bool horizontal, const CellGeometry& cell);

  bool in_annulus(double x, double z) const {
    const double r2 = x * x + z * z;
    return r2 >= ri2_ && r2 <= ro2_;
  }
  int square_index(double x, double z) const {
    const std::int64_t i = grid_cell(x);
    const std::int64_t j = grid_cell(z);
    if (i < i_min_ || j < i_min_ || i >= i_min_ + n_cells_ || j >= i_min_ + n_cells_) return -1;
    return table_[static_cast<std::size_t>((i - i_min_) * n_cells_ + (j - i_min_))];
  }
  // floor(v / side) corrected against the edges i * side.
  std::int64_t grid_cell(double v) const {
    auto i = static_cast<std::int64_t>(std::floor(v / side_));
    if (v < static_cast<double>(i) * side_) {
      --i;
    } else if (v >= static_cast<double>(i + 1) * side_) {
      ++i;
    }
    return i;
  }
  int ring_index(double r) const {
    if (!(r >= lo_) || !(r <= hi_)) return -1;
    auto k = static_cast<int>((r - lo_) / width_);
    if (k >= n_rings_) k = n_rings_ - 1;
    if (r < ring_edges_[k]) {
      --k;
    } else if (k + 1 < n_rings_ && r >= ring_edges_[k + 1]) {
      ++k;
    }
    return k;
  }

  SensorKind kind_;
  bool horizontal_;
  std::string spec_;
  std::vector<SensorShape> shapes_;
  double ri2_ = 0.0, ro2_ = 0.0;  // annulus bounds, squared
  double lo_ = 0.0, hi_ = 0.0;    // ring / wall range (rho or y)
  // square
  double side_ = 1.0;
  std::int64_t i_min_ = 0, n_cells_ = 0;
  std::vector<int> table_;
  // sector
  AngularGrid angular_{1};
  // ring
  int n_rings_ = 0;
  double width_ = 1.0;
  std::vector<double> ring_edges_;
};

}  // namespace shearcell::analysis
