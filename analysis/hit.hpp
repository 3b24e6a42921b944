#pragma once
// One particle-wall collision as the analysis sees it: the wall-log fields that stresses need
// (docs/run-file.md). The member names match checkpoints' WallRecord, so every binning template
// accepts either type.
#include <cstdint>

namespace shearcell::analysis {

struct Hit {
  double t = 0.0;             // s
  std::uint8_t wall = 0;      // 0 top, 1 bottom, 2 inner, 3 outer
  std::uint8_t glued = 0;     // 1: contact with a glued particle (wall = 0)
  double x = 0.0, y = 0.0, z = 0.0;     // contact point, <d>
  double jx = 0.0, jy = 0.0, jz = 0.0;  // impulse on the particle, rho_s <d>^4 / s
};

}  // namespace shearcell::analysis
