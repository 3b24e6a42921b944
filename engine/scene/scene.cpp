#include "engine/scene/scene.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "core/error.hpp"
#include "core/numerical_range.hpp"
#include "core/units.hpp"
#include "physics/contact_functions.hpp"

namespace shearcell {

double Scene::annulus_area() const {
  return units::annulus_area(r_inner, r_outer);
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

BottomMotion Scene::bottom_motion(std::span<const ControllerRow> steps) const {
  return {bottom_mode, bottom_oscillation(), steps};
}

Scene make_scene(const Config& c, const std::vector<double>& diameters) {
  return make_scene(c, solid_volume(diameters));
}

std::string volume_source(const Config& c) {
  const auto shown = [](double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.10g", x);
    return std::string(buf);
  };
  if (c.cell.geometry == Geometry::periodic && c.cell.box[0] > 0.0)
    return "cell.box = " + shown(c.cell.box[0]) + "," + shown(c.cell.box[1]) + "," + shown(c.cell.box[2]);
  if (c.cell.geometry == Geometry::couette && c.cell.height > 0.0) return "cell.height = " + shown(c.cell.height);
  return "cell.nu = " + shown(c.cell.nu);
}

double expected_solid_volume(const Config& c) {
  const double a = c.particles.d_min, b = c.particles.d_max;
  // <d^3> of the uniform distribution on [a, b]: (b^4 - a^4) / (4 (b - a)) = (a + b)(a^2 + b^2) / 4.
  const double d3 = a == b ? a * a * a : (a + b) * (a * a + b * b) / 4.0;
  return units::spheres_volume(static_cast<double>(c.particles.n), d3);
}

Scene make_scene(const Config& c, double v_free) {
  Scene s;
  s.geometry = c.cell.geometry;
  s.d_max = c.particles.d_max;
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

namespace shearcell {

namespace {

std::string number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", x);
  return buf;
}

}  // namespace

void check_scene(const Config& c, const Scene& s) {
  namespace nr = numerical_range;
  const std::string d_max = number(s.d_max);
  const auto far = [](double extent) {
    return "where positions resolve only to ulp(x) = " + number(nr::ulp(extent)) +
           " <d>, more than the 1e-9 <d> contacts are kept to: coordinates must stay below 2^23 = 8388608 <d> "
           "(docs/reliability.md, Numerical range)";
  };
  if (s.geometry == Geometry::periodic) {
    for (int a = 0; a < 3; ++a)
      if (!(s.box[a] < nr::max_coordinate)) {
        throw InputError(volume_source(c) + ": gives a periodic box side of " + number(s.box[a]) + " <d>, " +
                         far(s.box[a]));
      }
    return;
  }
  // The height from cell.nu (a given cell.height is checked with the configuration).
  const bool oscillating = s.bottom_mode == BottomMode::oscillating;
  const std::string height_from = volume_source(c);
  if (!(c.cell.height > 0.0) && !(std::isfinite(s.height) && s.height > s.d_max))
    throw InputError(height_from + ": gives a cell height H = V_free / (nu pi (R_o^2 - R_i^2)) = " +
                     number(s.height) + " <d> (" + std::to_string(c.particles.n) + " particles, R_i = " +
                     number(s.r_inner) + ", R_o = " + number(s.r_outer) + "): must be > particles.d_max = " + d_max +
                     " <d>");
  // The grid reaches d_max beyond the walls, and below the rest position to the oscillation's
  // trough or, for the stress-controlled wall, a whole height.
  if (!(s.r_outer + s.d_max < nr::max_coordinate))
    throw InputError("cell.r_outer = " + number(s.r_outer) + ": the cell reaches |x| = " +
                     number(s.r_outer + s.d_max) + " <d>, " + far(s.r_outer + s.d_max) + " (in <d>)");
  const double depth = s.bottom_mode == BottomMode::stress ? s.height : s.amplitude;
  if (!(s.y_top + s.d_max < nr::max_coordinate && depth + s.d_max < nr::max_coordinate)) {
    const double extent = std::max(s.y_top, depth) + s.d_max;
    const std::string what = oscillating && s.amplitude > s.y_top ? "bottom.amplitude = " + number(s.amplitude)
                                                                  : height_from;
    throw InputError(what + ": the cell reaches |y| = " + number(extent) + " <d>, " + far(extent));
  }
}

}  // namespace shearcell
