#pragma once
// Particles glued on the rotating top wall (docs/model.md): spheres with their centres on the top
// plane, rigidly rotating with it about +y, infinitely massive. A glued sphere's centre at time t
// is its centre at t = 0 rotated about +y by Omega_top t (rotate_about_y: the azimuth decreases
// by Omega_top t, matching the surface velocity Omega_top y-hat x r).
//
// Neighbour finding. In the wall's rotating frame the glued spheres are fixed, at the azimuth
// theta_g of their t = 0 centre; they are indexed by that angle. A free particle at lab azimuth
// theta_p(t) sits at psi(t) = theta_p(t) + Omega t in the rotating frame, and can touch glued
// sphere g only when |psi(t) - theta_g| <= delta = 2 asin(sigma_max / (2 R_i)) (both centres lie
// at radius >= R_i, so their horizontal distance is >= 2 R_i sin(|psi - theta_g| / 2)), when its
// radius is within a + a_g of the glued sphere's and its height within a + a_g of the plane. The
// search for one particle runs over a bounded window of its flight:
//   [max(t_in, zone entry), min(t_out, zone exit, end of the time slab)],
// [t_in, t_out] its flight inside its current cell, the zone the heights y > y_top - a - a_g,max,
// and the time slabs [m T, (m+1) T), T = 1 / |Omega_top| (one radian of wall rotation), the slab
// m containing max(now, window start). When the window is cut by the slab, the prediction asks to
// be repeated at the slab's end (a horizon event). Every quantity is a function of the stored
// state and the cell, apart from the slab, which is the same for every "now" up to the predicted
// event, so the executed events never depend on when a prediction was made (docs/checkpoints.md).
// Each candidate's contact is found exactly on the circular path by earliest_root
// (GluedSphereGap), candidates taken in the order the rotation brings them, each search ending at
// the best contact found so far.
#include <cstdint>
#include <limits>
#include <vector>

#include "core/rng.hpp"
#include "core/vec.hpp"
#include "physics/particle.hpp"

namespace shearcell {

// One glued particle: plain data, checkpointed with the run (EngineState).
struct GluedParticle {
  Vec3 c0 = Vec3::Zero();  // centre at t = 0 (y = y_top)
  double radius = 0.5;     // <d>
  bool operator==(const GluedParticle&) const = default;
};

// Its centre at time t: GluedPath (glued_path.hpp).


// The earliest glued contact of a free particle, if any, and the horizon (a time at which the
// prediction must be repeated, +inf if none).
struct GluedPrediction {
  double t = std::numeric_limits<double>::infinity();
  std::int32_t index = -1;
  double horizon = std::numeric_limits<double>::infinity();
};

class GluedSpheres {
 public:
  GluedSpheres() = default;
  GluedSpheres(std::vector<GluedParticle> glued, double omega_top, double y_top, double r_inner,
               double free_radius_max, double tolerance);

  std::size_t size() const { return glued_.size(); }
  const GluedParticle& operator[](std::size_t g) const { return glued_[g]; }
  const std::vector<GluedParticle>& all() const { return glued_; }
  double max_radius() const { return max_radius_; }
  double omega() const { return omega_; }

  // p: the stored state; [t_in, t_out]: its flight in its current cell; now: the current time.
  GluedPrediction predict(const Particle& p, double t_in, double t_out, double now) const;

  // Reference for the tests (docs/architecture.md, References): the same window, every glued sphere searched over all of
  // it, no index.
  GluedPrediction predict_brute_force(const Particle& p, double t_in, double t_out, double now) const;

 private:
  std::vector<GluedParticle> glued_;
  std::vector<double> rho_;          // radius of each centre's circle
  std::vector<double> angle_;        // sorted rotating-frame azimuths in [0, 2 pi)
  std::vector<std::int32_t> order_;  // glued index of angle_[k]
  double omega_ = 0.0, y_top_ = 0.0, max_radius_ = 0.0;
  double half_width_ = 0.0;  // delta (rad)
  double slab_ = std::numeric_limits<double>::infinity();  // T = 1 / |Omega|
  double tolerance_ = 1e-12;
};

}  // namespace shearcell
