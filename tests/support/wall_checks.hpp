#pragma once
// Independent checks of wall contacts for the wall tests: where each wall is at an instant,
// computed here in long double from the configuration (not through the engine's wall types),
// and an observer that measures every contact against it.
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "engine/observers/observer.hpp"
#include "engine/simulation/simulation.hpp"

namespace shearcell::testing {

// Bottom-wall height at t for the fixed and oscillating modes; for the stress mode from the
// controller rows seen so far.
class BottomTrack {
 public:
  explicit BottomTrack(const Config& c) : c_(c) {}
  double at(double t) const {
    switch (c_.bottom.mode) {
      case BottomMode::fixed: return 0.0;
      case BottomMode::oscillating: {
        const long double psi = static_cast<long double>(c_.bottom.angular_frequency) * t + c_.bottom.phase;
        return static_cast<double>(c_.bottom.amplitude * std::sin(psi));
      }
      case BottomMode::stress: {
        if (rows.empty() || t < rows.back().t) return std::numeric_limits<double>::quiet_NaN();
        return rows.back().yb + rows.back().vb * (t - rows.back().t);
      }
    }
    return 0.0;
  }
  std::vector<ControllerStep> rows;

 private:
  Config c_;
};

// Glued centre at t, from its azimuth (independent of rotate_about_y).
inline Vec3 glued_centre_reference(const GluedParticle& g, double omega, double t) {
  const long double rho = std::hypot(static_cast<long double>(g.c0.x()), static_cast<long double>(g.c0.z()));
  const long double th = std::atan2(static_cast<long double>(g.c0.z()), static_cast<long double>(g.c0.x())) -
                         static_cast<long double>(omega) * t;
  return Vec3(static_cast<double>(rho * std::cos(th)), g.c0.y(), static_cast<double>(rho * std::sin(th)));
}

// Measures, at every wall and glued contact, the particle's centre (its stored state, streamed
// to the contact instant by the collision) against the contact point and the wall's geometry.
class ContactChecker : public Observer {
 public:
  ContactChecker(const Simulation& sim, const std::vector<GluedParticle>& glued)
      : bottom(sim.config()), sim_(sim), glued_(glued) {}
  bool wants_wall(WallId) const override { return true; }
  void on_controller(const ControllerStep& s) override { bottom.rows.push_back(s); }
  void on_wall_contact(const WallContact& c) override {
    const Particle& p = sim_.particles()[c.pid];
    const Scene& s = sim_.scene();
    const double a = p.radius;
    worst_time = std::max(worst_time, std::abs(p.t - c.t));
    // The contact point lies on the particle's surface ...
    worst_surface = std::max(worst_surface, std::abs((c.point - p.r).norm() - a));
    worst_d = std::max(worst_d, std::abs(c.d - 2.0 * a));
    // ... and on the wall.
    double err = 0.0;
    if (c.glued) {
      // The nearest glued centre at that instant, at distance a_g from the point and a + a_g from
      // the particle's centre.
      double best = std::numeric_limits<double>::infinity();
      for (const GluedParticle& g : glued_) {
        const Vec3 cg = glued_centre_reference(g, s.top_omega, c.t);
        const double e = std::max(std::abs((c.point - cg).norm() - g.radius), std::abs((p.r - cg).norm() - a - g.radius));
        best = std::min(best, e);
      }
      err = best;
      ++glued;
    } else {
      const double rho_c = std::hypot(c.point.x(), c.point.z());
      const double rho_p = std::hypot(p.r.x(), p.r.z());
      switch (c.wall) {
        case WallId::top: err = std::max(std::abs(c.point.y() - s.y_top), std::abs(s.y_top - p.r.y() - a)); break;
        case WallId::bottom: {
          const double yb = bottom.at(c.t);
          err = std::max(std::abs(c.point.y() - yb), std::abs(p.r.y() - a - yb));
          worst_vb = std::max(worst_vb, std::abs(c.vb - bottom_velocity(c.t)));
          break;
        }
        case WallId::inner: err = std::max(std::abs(rho_c - s.r_inner), std::abs(rho_p - a - s.r_inner)); break;
        case WallId::outer: err = std::max(std::abs(rho_c - s.r_outer), std::abs(s.r_outer - rho_p - a)); break;
      }
      ++count[static_cast<int>(c.wall)];
    }
    double& w = c.glued ? worst_glued : worst_wall[static_cast<int>(c.wall)];
    w = std::max(w, err);
  }
  double bottom_velocity(double t) const {
    const Config& c = sim_.config();
    switch (c.bottom.mode) {
      case BottomMode::fixed: return 0.0;
      case BottomMode::oscillating:
        return c.bottom.amplitude * c.bottom.angular_frequency *
               static_cast<double>(std::cos(static_cast<long double>(c.bottom.angular_frequency) * t + c.bottom.phase));
      case BottomMode::stress: return bottom.rows.empty() ? 0.0 : bottom.rows.back().vb;
    }
    return 0.0;
  }

  BottomTrack bottom;
  std::array<double, 4> worst_wall{};
  std::array<long, 4> count{};
  double worst_glued = 0.0, worst_surface = 0.0, worst_time = 0.0, worst_d = 0.0, worst_vb = 0.0;
  long glued = 0;

 private:
  const Simulation& sim_;
  std::vector<GluedParticle> glued_;
};

}  // namespace shearcell::testing
