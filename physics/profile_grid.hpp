#pragma once
// The bins of the profiles (docs/run-file.md) for a fixed set of spheres: slabs in y and shells about the
// cell's axis, and for each sphere its exact volume in every bin it reaches and the bins of its
// centre. The profiles' accumulator (profile_accumulator.hpp), online and re-binned from
// snapshots alike, bins with it.
//
// Per sphere and sample: the slabs' volumes from the closed forms of sphere_volume.hpp, the
// shells' from the Chebyshev tables of ShellVolumes (within 2e-13 of the exact value, relative to
// the sphere's volume), with what they need of the sphere's radius computed once.
#include <cstddef>
#include <span>
#include <vector>

#include "core/vec.hpp"
#include "physics/sphere_volume.hpp"

namespace shearcell {

class ProfileGrid {
 public:
  // Sphere i has radius radii[i]; edges ascending, at least two each.
  ProfileGrid(std::vector<double> y_edges, std::vector<double> r_edges, std::span<const double> radii);

  std::size_t spheres() const { return sphere_.size(); }

  // Sphere i with its centre at c, rho = axis_distance(c): its volume in each y bin it reaches
  // (in y, iy ascending) and in each radial shell (in r, ir ascending), volumes > 0.
  void volumes(std::size_t i, const Vec3& c, double rho, std::vector<BinVolume>& y,
               std::vector<BinVolume>& r) const {
    volumes(i, c.y(), rho, y, r);
  }
  // The same for a centre at height y (all the bins need of it besides rho).
  void volumes(std::size_t i, double y_centre, double rho, std::vector<BinVolume>& y,
               std::vector<BinVolume>& r) const {
    sphere_slab_bin_volumes(y_centre, radius_[i], y_, y);
    shells_.volumes_at(rho, radius_[i], sphere_[i], r);
  }
  // The same numbers (bins of zero volume aside) and the bins of the centre when the sphere
  // reaches at most two bins of each family, none beyond the edges: true; false otherwise
  // (the outputs unspecified), where volumes() is needed.
  bool two_bins(std::size_t i, double y_centre, double rho, TwoBins& y, TwoBins& r) const {
    return slab_two_bins(y_centre, radius_[i], y_, y) && shells_.two_shells(rho, radius_[i], sphere_[i], r);
  }
  // The bins of a centre at height y and distance rho from the axis (-1 or the bin count where it
  // lies outside the grid, as std::upper_bound - 1).
  int y_bin(double y) const { return y_.last_at_or_below(y); }
  int r_bin(double rho) const { return r_.last_at_or_below(rho); }

 private:
  BinEdges y_, r_;
  ShellVolumes shells_;
  std::vector<double> radius_;
  std::vector<ShellVolumes::Sphere> sphere_;
};

}  // namespace shearcell
