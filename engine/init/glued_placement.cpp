#include "engine/init/glued_placement.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "core/units.hpp"
#include "engine/scene/config.hpp"
#include "engine/scene/scene.hpp"

namespace shearcell {

namespace {
constexpr double two_pi = 2.0 * units::pi;
}  // namespace

std::vector<GluedParticle> place_glued_particles(const Config& c, const Scene& s, Rng& rng) {
  const int n = c.top.glued;
  std::vector<GluedParticle> out;
  out.reserve(static_cast<std::size_t>(n));
  constexpr int max_attempts = 100000;
  double area = 0.0;
  for (int k = 0; k < n; ++k) {
    const double d = c.particles.d_min == c.particles.d_max ? c.particles.d_min
                                                            : rng.uniform(c.particles.d_min, c.particles.d_max);
    const double a = 0.5 * d;
    const double r_lo = s.r_inner + a, r_hi = s.r_outer - a;
    bool placed = false;
    for (int attempt = 0; attempt < max_attempts && !placed; ++attempt) {
      // Uniform over the annulus area.
      const double rho = std::sqrt(rng.uniform(r_lo * r_lo, r_hi * r_hi));
      const double theta = rng.uniform(0.0, two_pi);
      const Vec3 c0(rho * std::cos(theta), s.y_top, rho * std::sin(theta));
      placed = std::none_of(out.begin(), out.end(), [&](const GluedParticle& g) {
        return (g.c0 - c0).squaredNorm() < (g.radius + a) * (g.radius + a);
      });
      if (placed) out.push_back(GluedParticle{c0, a});
    }
    if (!placed) {
      std::ostringstream m;
      m.precision(3);
      m << "top.glued = " << n << ": cannot place glued particle " << k
        << " without overlap after " << max_attempts << " attempts (area fraction reached "
        << area / s.annulus_area() << "); lower top.glued";
      throw InputError(m.str());
    }
    area += units::pi * a * a;
  }
  return out;
}

}  // namespace shearcell
