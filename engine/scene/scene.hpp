#pragma once
// The physical scene a configuration describes: geometry, wall motion and the contact laws of
// every kind of surface. Built once from the Config; the engine reads it, never changes it.
#include <array>
#include <span>
#include <string>
#include <vector>

#include "physics/bottom_motion.hpp"
#include "physics/contact_law.hpp"
#include "core/vec.hpp"
#include "engine/scene/config.hpp"

namespace shearcell {

struct Scene {
  Geometry geometry = Geometry::couette;
  // periodic
  Vec3 box = Vec3::Zero();
  // couette: annulus R_i <= rho <= R_o, bottom wall rest position y = 0, top wall at y_top = H
  double r_inner = 0.0, r_outer = 0.0;
  double height = 0.0, y_top = 0.0;
  double top_omega = 0.0, bottom_omega = 0.0;
  BottomMode bottom_mode = BottomMode::fixed;
  double amplitude = 0.0, angular_frequency = 0.0, phase = 0.0;
  // stress-controlled bottom (docs/model.md): target sigma-bar, dead band delta-sigma, speed v-bar_b,
  // controller interval dtau
  double stress = 0.0, stress_band = 0.0, stress_vmax = 0.0, dtau = 0.0;
  double y_bottom_start = 0.0;  // bottom wall height at run.start_time, where a new run is packed
  int glued = 0;  // particles glued on the top wall
  double root_tolerance = 1e-12;  // <d>: earliest-root tolerance (oscillating wall, glued spheres)
  double d_max = 1.0;  // largest free-particle diameter: the contact range of the cell grid

  ContactLaw particle_law, top_law, bottom_law, inner_law, outer_law;
  double tc = 0.0;  // TC model time (s), 0 = off

  double annulus_area() const;      // pi (R_o^2 - R_i^2)
  // The space a new run is packed in: the periodic box, or the annulus from the bottom wall's
  // position at run.start_time to the top.
  double packing_volume() const {
    return geometry == Geometry::periodic ? box.prod() : annulus_area() * (y_top - y_bottom_start);
  }
  double characteristic_speed() const;  // |Omega_top| (R_i + R_o)/2, for the scaled energy
  // Whether any contact loses energy: the particles' law, and in the Couette cell the walls'
  // (glued contacts follow the particles' law). Elastic, smooth spheres in a periodic box, or
  // between elastic, smooth walls, cannot collapse.
  bool dissipates() const;
  // The bottom wall's motion (bottom_motion.hpp); a stress-controlled wall's from its
  // controller's steps, 0 without them.
  Oscillation bottom_oscillation() const { return {amplitude, angular_frequency, phase}; }
  BottomMotion bottom_motion(std::span<const ControllerRow> steps) const;
  double bottom_at(double t) const { return bottom_motion({}).position(t); }
};

// Volume of the free particles, sum of (pi/6) d^3.
double solid_volume(const std::vector<double>& diameters);

// The scene for a configuration and the drawn diameters (the cell height comes from nu unless
// cell.height is given; the periodic cube from nu unless cell.box is given).
Scene make_scene(const Config& config, const std::vector<double>& diameters);
// The same for a given volume of the free particles.
Scene make_scene(const Config& config, double solid_volume);
// What sets a scene's packing volume, for messages: "cell.nu = 0.4", "cell.height = 12",
// "cell.box = 8,8,8".
std::string volume_source(const Config& config);
// The volume N (pi/6) <d^3> that particles.n diameters uniform in [d_min, d_max] fill on average:
// the scene a configuration gives before its diameters are drawn (the memory estimate).
double expected_solid_volume(const Config& config);

// Refuses (InputError, one line naming the key, its value and the derived value) a scene whose
// derived quantities the engine cannot hold, before anything is packed: a cell height from cell.nu
// that leaves no room for a particle; coordinates beyond numerical_range::max_coordinate, where
// positions no longer resolve 1e-9 <d>. (Whether the particles fit, also above an oscillating
// bottom at its highest, is the packer's check_packing_reach.)
void check_scene(const Config& config, const Scene& scene);

}  // namespace shearcell
