#pragma once
// Synthetic wall logs for the analysis tests: Poisson impacts, uniform over an annulus, with
// Gamma-distributed normal impulses. Fixed seeds only.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "analysis/cell_geometry.hpp"
#include "analysis/hit.hpp"

namespace shearcell::analysis::synth {

struct SyntheticLog {
  double rate = 100.0;       // impacts per unit area per second on the chosen wall
  double t_end = 1.0;        // s; impacts in [0, t_end)
  double shape = 2.0;        // Gamma shape of |J_y| (n0 = shape - 1)
  double scale = 1.0;        // Gamma scale of |J_y|
  double tangential = 0.5;   // J_t = tangential * |J_y| * (1 + 0.3 N(0,1))
  std::uint8_t wall = 1;     // bottom
  std::uint64_t seed = 1;
};

// Impacts in time order on a horizontal wall of the cell. J_y points into the cell (+y on the
// bottom, -y on the top), J_t along e_t = sign(Omega_top) (z, 0, -x)/rho.
inline std::vector<Hit> make_log(const CellGeometry& cell, const SyntheticLog& spec) {
  std::mt19937_64 rng(spec.seed);
  std::poisson_distribution<std::int64_t> count(spec.rate * cell.base_area() * spec.t_end);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::gamma_distribution<double> g(spec.shape, spec.scale);
  std::normal_distribution<double> nrm(0.0, 1.0);
  const std::int64_t n = count(rng);
  std::vector<double> times(static_cast<std::size_t>(n));
  for (auto& t : times) t = spec.t_end * u(rng);
  std::sort(times.begin(), times.end());
  std::vector<Hit> log;
  log.reserve(times.size());
  const double ri2 = cell.r_inner * cell.r_inner, ro2 = cell.r_outer * cell.r_outer;
  const double sign = cell.tangent_sign();
  for (double t : times) {
    const double rho = std::sqrt(ri2 + (ro2 - ri2) * u(rng));
    const double th = 2.0 * units::pi * u(rng);
    Hit h;
    h.t = t;
    h.wall = spec.wall;
    h.x = rho * std::cos(th);
    h.z = rho * std::sin(th);
    h.y = spec.wall == 0 ? cell.height : 0.0;
    const double jn = g(rng);
    h.jy = spec.wall == 0 ? -jn : jn;
    const double jt = spec.tangential * jn * (1.0 + 0.3 * nrm(rng));
    h.jx = sign * jt * h.z / rho;
    h.jz = -sign * jt * h.x / rho;
    log.push_back(h);
  }
  return log;
}

}  // namespace shearcell::analysis::synth
