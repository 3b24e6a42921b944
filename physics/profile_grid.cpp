#include "physics/profile_grid.hpp"

#include <algorithm>
#include <utility>

namespace shearcell {

namespace {

// The tables span the spheres' radii (none: an empty range, every cut by quadrature).
std::pair<double, double> radius_range(std::span<const double> radii) {
  if (radii.empty()) return {0.0, 0.0};
  const auto [lo, hi] = std::minmax_element(radii.begin(), radii.end());
  return {*lo, *hi};
}

}  // namespace

ProfileGrid::ProfileGrid(std::vector<double> y_edges, std::vector<double> r_edges, std::span<const double> radii)
    : y_(std::move(y_edges)),
      r_(r_edges),
      shells_(std::move(r_edges), radius_range(radii).first, radius_range(radii).second),
      radius_(radii.begin(), radii.end()) {
  sphere_.reserve(radius_.size());
  for (const double a : radius_) sphere_.push_back(shells_.sphere(a));
}

}  // namespace shearcell
