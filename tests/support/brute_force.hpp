#pragma once
// Plain, obviously-correct references for the engine's fast paths (docs/architecture.md, References): all-pairs overlap
// checks and the earliest collision of a state by brute force over every pair and wall.
#include <cmath>
#include <limits>
#include <span>

#include "physics/particle.hpp"
#include "engine/scene/scene.hpp"

namespace shearcell::testing {

inline Vec3 periodic_separation(const Scene& s, Vec3 d) {
  if (s.geometry == Geometry::periodic)
    for (int k = 0; k < 3; ++k) d[k] -= s.box[k] * std::round(d[k] / s.box[k]);
  return d;
}

// Largest overlap of two particles (> 0 means overlapping) in a streamed state.
inline double worst_pair_overlap(const Scene& s, std::span<const Particle> ps) {
  double worst = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < ps.size(); ++i)
    for (std::size_t j = i + 1; j < ps.size(); ++j) {
      const double d = periodic_separation(s, ps[i].r - ps[j].r).norm();
      worst = std::max(worst, ps[i].radius + ps[j].radius - d);
    }
  return worst;
}

// Largest penetration of a particle into a wall of the Couette cell with the bottom at y_b.
inline double worst_wall_overlap(const Scene& s, std::span<const Particle> ps, double y_b = 0.0) {
  double worst = -std::numeric_limits<double>::infinity();
  for (const Particle& p : ps) {
    const double rho = std::hypot(p.r.x(), p.r.z());
    worst = std::max({worst, p.r.y() + p.radius - s.y_top, y_b + p.radius - p.r.y(),
                      s.r_inner + p.radius - rho, rho + p.radius - s.r_outer});
  }
  return worst;
}

struct BruteEvent {
  double t = std::numeric_limits<double>::infinity();
  int i = -1, j = -1;  // j < 0: wall -j-1 (0 top, 1 bottom, 2 inner, 3 outer)
};

// Earliest contact of any pair or any particle with a wall, from a state streamed to time t0,
// by solving every pair's quadratic directly (textbook form; approaching pairs only).
inline BruteEvent earliest_collision(const Scene& s, std::span<const Particle> ps, double t0) {
  BruteEvent best;
  auto offer = [&](double t, int i, int j) {
    if (t >= t0 && t < best.t) best = {t, i, j};
  };
  for (std::size_t i = 0; i < ps.size(); ++i) {
    for (std::size_t j = i + 1; j < ps.size(); ++j) {
      const Vec3 dr = periodic_separation(s, ps[i].r - ps[j].r);
      const Vec3 dv = ps[i].v - ps[j].v;
      const double sigma = ps[i].radius + ps[j].radius;
      const double a = dv.dot(dv), b = dr.dot(dv), c = dr.dot(dr) - sigma * sigma;
      if (b >= 0.0) continue;
      const double disc = b * b - a * c;
      if (disc < 0.0) continue;
      offer(t0 + (-b - std::sqrt(disc)) / a, static_cast<int>(i), static_cast<int>(j));
    }
    if (s.geometry != Geometry::couette) continue;
    const Particle& p = ps[i];
    if (p.v.y() > 0) offer(t0 + (s.y_top - p.radius - p.r.y()) / p.v.y(), static_cast<int>(i), -1);
    if (p.v.y() < 0) offer(t0 + (p.radius - p.r.y()) / p.v.y(), static_cast<int>(i), -2);
    const double a = p.v.x() * p.v.x() + p.v.z() * p.v.z();
    const double b = p.r.x() * p.v.x() + p.r.z() * p.v.z();
    const double rho2 = p.r.x() * p.r.x() + p.r.z() * p.r.z();
    const double ri = s.r_inner + p.radius, ro = s.r_outer - p.radius;
    if (a > 0) {
      const double di = b * b - a * (rho2 - ri * ri);
      if (b < 0 && di >= 0) offer(t0 + (-b - std::sqrt(di)) / a, static_cast<int>(i), -3);
      const double dout = b * b - a * (rho2 - ro * ro);
      if (dout >= 0) offer(t0 + (-b + std::sqrt(dout)) / a, static_cast<int>(i), -4);
    }
  }
  return best;
}

}  // namespace shearcell::testing
