#pragma once
// The parts of a run's geometry that the analysis needs (docs/model.md), in the engine's units.
#include <cmath>

#include "core/units.hpp"

namespace shearcell::analysis {

struct CellGeometry {
  double r_inner = 8.0;      // <d>
  double r_outer = 12.0;     // <d>
  double height = 0.0;       // <d>: y_top, the cell height at rest (side-wall sensors span [0, H])
  double top_omega = 10.0;   // rad/s about +y
  double bottom_omega = 0.0; // rad/s about +y

  // A_base = pi (Ro^2 - Ri^2), the area of a horizontal wall.
  double base_area() const { return units::pi * (r_outer * r_outer - r_inner * r_inner); }
  // sign(Omega_top) of e_t = sign(Omega_top) y x r_hat; a top wall at rest counts as positive.
  double tangent_sign() const { return top_omega < 0.0 ? -1.0 : 1.0; }
};

}  // namespace shearcell::analysis
