#include "engine/scene/scene.hpp"

#include <algorithm>
#include <cmath>

#include "engine/core/units.hpp"
#include "engine/dynamics/contact_functions.hpp"

namespace shearcell {

double Scene::annulus_area() const {
  return units::pi * (r_outer * r_outer - r_inner * r_inner);
}

double Scene::characteristic_speed() const {
  return std::abs(top_omega) * 0.5 * (r_inner + r_outer);
}

bool Scene::dissipates() const {
  if (!particle_law.elastic_smooth()) return true;
  if (geometry == Geometry::periodic) return false;
  return !(top_law.elastic_smooth() && bottom_law.elastic_smooth() && inner_law.elastic_smooth() &&
           outer_law.elastic_smooth());
}

double solid_volume(const std::vector<double>& diameters) {
  double v = 0.0;
  for (double d : diameters) v += units::sphere_volume(d);
  return v;
}

double Scene::bottom_at(double t) const {
  return bottom_mode == BottomMode::oscillating ? amplitude * std::sin(reduced_phase(angular_frequency, t, phase)) : 0.0;
}

Scene make_scene(const Config& c, const std::vector<double>& diameters) {
  Scene s;
  s.geometry = c.cell.geometry;
  s.d_max = c.particles.d_max;
  const double v_free = solid_volume(diameters);
  if (c.cell.geometry == Geometry::periodic) {
    if (c.cell.box[0] > 0.0) {
      s.box = Vec3(c.cell.box[0], c.cell.box[1], c.cell.box[2]);
    } else {
      const double side = std::cbrt(v_free / c.cell.nu);
      s.box = Vec3(side, side, side);
    }
  } else {
    s.r_inner = c.cell.r_inner;
    s.r_outer = c.cell.r_outer;
    s.height = c.cell.height > 0.0 ? c.cell.height : v_free / (c.cell.nu * s.annulus_area());
    s.y_top = s.height;
    s.top_omega = c.top.omega;
    s.bottom_omega = c.bottom.omega;
    s.bottom_mode = c.bottom.mode;
    s.amplitude = c.bottom.mode == BottomMode::oscillating ? c.bottom.amplitude : 0.0;
    s.angular_frequency = c.bottom.angular_frequency;
    s.phase = c.bottom.phase;
    if (c.bottom.mode == BottomMode::stress) {
      s.stress = c.bottom.stress;
      s.stress_band = c.bottom.tolerance;
      s.stress_vmax = c.bottom.vmax;
      s.dtau = c.bottom.dtau;
    }
    if (c.bottom.mode == BottomMode::oscillating) s.y_bottom_start = s.bottom_at(c.run.start_time);
    s.glued = c.top.glued;
  }
  s.root_tolerance = c.run.root_tolerance;
  s.particle_law = ContactLaw(c.particles.material);
  s.top_law = ContactLaw(c.top.material);
  s.bottom_law = ContactLaw(c.bottom.material);
  s.inner_law = ContactLaw(c.inner);
  s.outer_law = ContactLaw(c.outer);
  s.tc = c.run.tc;
  return s;
}

}  // namespace shearcell
