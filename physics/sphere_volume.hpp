#pragma once
// Exact volume of a sphere inside the profile bins of docs/run-file.md: horizontal slabs y0 <= y <= y1,
// cylindrical shells about the cell axis r0 <= rho <= r1 (rho = sqrt(x^2 + z^2)), and their
// intersections, so that volume fractions come from the part of each sphere inside a bin rather
// than from centre counting.
//
// Slabs are spherical-cap differences (closed form, written without cancellation). Cylinders
// have no elementary closed form: the volume inside rho <= R is the integral over y of the area
// of the lens between the sphere's circular cross-section (radius s(y), centre at distance d
// from the axis) and the disk rho <= R. With y - y_c = a sin(theta) the integrand is smooth in
// theta except at the kinks where the cross-section becomes tangent to the circle rho = R
// (s = |R - d| or s = R + d); the theta range is split there, pieces where the cross-section
// lies wholly inside, outside or around the disk are done in closed form, and each lens piece
// by Gauss–Legendre quadrature after the endpoint-clustering map x = (3t - t^3)/2, which turns
// the (s - k)^{3/2} behaviour at a kink into an analytic integrand. Accuracy: absolute error
// below 1e-13 of the sphere's volume (tests/test_sphere_volume.cpp holds it against an
// independent long-double reference).
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <span>
#include <utility>
#include <vector>

#include "core/vec.hpp"

namespace shearcell {

// Distance of c from the cell's axis (the y axis), as the profiles bin spheres by it, online and
// offline alike: sqrt(x^2 + z^2) (hypot's guard against overflow costs ~20 ns and positions are
// nowhere near it).
inline double axis_distance(const Vec3& c) { return std::sqrt(c.x() * c.x() + c.z() * c.z()); }

// Ascending bin edges and the searches the profiles make for every sphere, each started from a
// guess for evenly spaced edges (the profiles' grids) and corrected by walking, so that any
// ascending edges give std::upper_bound's and std::lower_bound's answers.
class BinEdges {
 public:
  explicit BinEdges(std::vector<double> edges);
  std::size_t size() const { return e_.size(); }
  double operator[](std::size_t i) const { return e_[i]; }
  // Index of the last edge <= v (-1 if none): std::upper_bound - 1.
  int last_at_or_below(double v) const {
    if (e_.empty()) return -1;
    if (std::isnan(v)) return static_cast<int>(std::upper_bound(e_.begin(), e_.end(), v) - e_.begin()) - 1;
    return walk_to_last_at_or_below(guess(v), v);
  }
  // Index of the first edge >= v (size() if none): std::lower_bound.
  int first_at_or_above(double v) const {
    if (std::isnan(v)) return static_cast<int>(std::lower_bound(e_.begin(), e_.end(), v) - e_.begin());
    return walk_to_first_at_or_above(guess(v), v);
  }
  // The edge range [first, last] of the bins [e_k, e_k+1] that (lo, hi) overlaps: first = last
  // edge <= lo, last = first edge >= hi, clamped to the grid.
  std::pair<int, int> touched(double lo, double hi) const {
    const auto n = static_cast<int>(e_.size());
    return {std::max(last_at_or_below(lo), 0), std::min(first_at_or_above(hi), n - 1)};
  }

 private:
  // Without a finite span (fewer than two edges, an infinite edge) the walk starts at 0; an
  // infinite v is clamped to the ends.
  int guess(double v) const {
    if (!(scale_ > 0.0)) return 0;
    const double g = (v - origin_) * scale_;
    const auto last = static_cast<int>(e_.size()) - 1;
    return g > 0.0 ? (g < last ? static_cast<int>(g) : last) : 0;
  }
  // The walks that correct a guess i of an edge index at v (not NaN) into the answers (any guess
  // gives them; a good one takes no step).
  int walk_to_last_at_or_below(int i, double v) const {
    const auto n = static_cast<int>(e_.size());
    while (i >= 0 && e_[i] > v) --i;
    while (i + 1 < n && e_[i + 1] <= v) ++i;
    return i;
  }
  int walk_to_first_at_or_above(int i, double v) const {
    const auto n = static_cast<int>(e_.size());
    while (i > 0 && e_[i - 1] >= v) --i;
    while (i < n && e_[i] < v) ++i;
    return i;
  }
  std::vector<double> e_;
  double origin_ = 0.0, scale_ = 0.0;  // guess = (v - origin) * scale; scale 0: no guess
};

// Volume of the sphere (centre c, radius a) with y0 <= y <= y1.
double sphere_slab_volume(const Vec3& c, double a, double y0, double y1);

// Volume of the sphere inside the cylinder rho <= R about the y axis, with y0 <= y <= y1.
double sphere_cylinder_volume(const Vec3& c, double a, double R,
                              double y0 = -std::numeric_limits<double>::infinity(),
                              double y1 = std::numeric_limits<double>::infinity());

// Volume of the sphere inside the shell r0 <= rho <= r1 (r0 may be 0, r1 may be +inf).
double sphere_shell_volume(const Vec3& c, double a, double r0, double r1);

// Volume of the sphere inside r0 <= rho <= r1 and y0 <= y <= y1.
double sphere_shell_slab_volume(const Vec3& c, double a, double r0, double r1, double y0,
                                double y1);

// The sphere's share of bin (iy, ir) = [y_edges[iy], y_edges[iy+1]] x [r_edges[ir], r_edges[ir+1]].
struct BinVolume {
  int iy;
  int ir;
  double volume;
};

// Replaces `out` by the sphere's volume in every bin of the grid y_edges x r_edges that it
// overlaps (volume > 0), in order of iy then ir. Edges must be ascending; infinite outer edges
// are allowed (r_edges = {0, inf} bins in y only). Only bins within the sphere's extent are
// visited, and each radial edge that cuts the sphere costs one quadrature per y bin.
void sphere_bin_volumes(const Vec3& c, double a, std::span<const double> y_edges,
                        std::span<const double> r_edges, std::vector<BinVolume>& out);

// The same for slabs only (ir = 0 throughout).
void sphere_slab_bin_volumes(const Vec3& c, double a, std::span<const double> y_edges,
                             std::vector<BinVolume>& out);
// The same numbers for a sphere at height y, with the edges' searches of BinEdges (the online
// profiles, once per sphere and sample).
void sphere_slab_bin_volumes(double y, double a, const BinEdges& y_edges, std::vector<BinVolume>& out);

// A sphere's volume in the one or two bins of a family it reaches (the profiles' common case:
// bins at least as wide as the spheres), and the bin of its centre. With one bin, both entries
// name it and the second volume is 0 (adding it to a sum changes nothing).
struct TwoBins {
  int bin[2];
  double volume[2];
  int centre;
};
// The volume of the ball |x| <= a between the planes u0 <= u <= u1 (u measured from its centre),
// as sphere_slab_bin_volumes takes it for each bin.
double slab_bin_volume(double a, double u0, double u1);
// sphere_slab_bin_volumes(y, a, y_edges, out) and y_edges.last_at_or_below(y) when the sphere
// reaches at most two bins and none beyond the edges: the same numbers (bins of zero volume
// aside), and true; false (out unspecified) otherwise.
bool slab_two_bins(double y, double a, const BinEdges& y_edges, TwoBins& out);

// Radial shells of many spheres over all y (the online profiles of docs/run-file.md), fast: a sphere cut
// by a shell edge R needs V_R(a, d), its volume inside rho <= R, which costs one adaptive
// quadrature above (microseconds). V_R / a^3 is an analytic function of x = (R - d) / a on
// [-1, 1] and of a over the run's radii, so per edge a 2-D Chebyshev interpolant built from the
// quadrature at Chebyshev nodes replaces it: 60 multiply-adds per cut in the Couette cell. Each
// table is built on first use and checked against the quadrature on a finer set of points before
// it is used; a table that misses the tolerance (e.g. an edge not much larger than the spheres, near
// the axis) is not used, nor is a sphere whose radius lies outside [a_min, a_max]: those take the
// quadrature. Tolerance: |interpolant - quadrature| <= kTolerance of the sphere's volume, about
// the quadrature's own accuracy (so within 2e-13 of the exact volume, tests/test_sphere_volume.cpp).
// A sphere inside one shell gets the same volume as sphere_bin_volumes, bit for bit.
class ShellVolumes {
 public:
  static constexpr double kTolerance = 2e-14;
  static constexpr int kMaxAlphaDegree = 12;
  ShellVolumes(std::vector<double> r_edges, double a_min, double a_max);
  ~ShellVolumes();
  ShellVolumes(ShellVolumes&&) noexcept;
  ShellVolumes& operator=(ShellVolumes&&) noexcept;
  // What the shells' volumes need of a sphere's radius a, computed once per sphere (a particle's
  // radius never changes): its volume, 1 / a and T_j(alpha) of the degrees the Couette cell's
  // tables use (one cache line; a table of a higher degree in a computes the rest per cut).
  static constexpr int kSphereAlphaDegree = 6;
  struct Sphere {
    double ball = 0.0, inverse = 0.0;
    std::array<double, kSphereAlphaDegree> t{};
  };
  Sphere sphere(double a) const;
  // As sphere_bin_volumes(c, a, {-inf, inf}, r_edges, out) (iy = 0), to within kTolerance.
  void volumes(const Vec3& c, double a, std::vector<BinVolume>& out) const;
  // The same for a centre at distance d = axis_distance(c) from the axis.
  void volumes_at(double d, double a, std::vector<BinVolume>& out) const { volumes_at(d, a, sphere(a), out); }
  // The same with s = sphere(a).
  void volumes_at(double d, double a, const Sphere& s, std::vector<BinVolume>& out) const;
  // volumes_at(d, a, s, out) and the shell of the centre, as slab_two_bins does for slabs.
  bool two_shells(double d, double a, const Sphere& s, TwoBins& out) const;
  // Edges whose table has been built and passed its check (for the tests and benchmarks).
  int tables_in_use() const;
  // The degree in the radius of an edge's table (0 if it has none in use).
  int table_alpha_degree(std::size_t edge) const;

 private:
  struct Table;
  double inside(std::size_t edge, double a, double d, const Sphere& s) const;
  double alpha(double a) const;
  // The edge's table, built at its first use.
  const Table& table(std::size_t edge) const {
    const Table* t = tables_[edge].get();
    return t ? *t : build_table(edge);
  }
  const Table& build_table(std::size_t edge) const;
  BinEdges edges_;
  double a_min_, a_max_;
  bool monodisperse_;
  double mid_, half_;  // alpha = (a - mid) / half
  mutable std::vector<std::unique_ptr<Table>> tables_;
};

// Index of the last edge <= v (-1 if none): std::upper_bound - 1 (BinEdges for many searches on
// one grid).
int last_at_or_below(std::span<const double> edges, double v);

// Area of the intersection of a disk of radius s whose centre is at distance d from the origin
// with the disk of radius R about the origin (the integrand above; exposed for the tests).
double disk_overlap_area(double s, double R, double d);

}  // namespace shearcell
