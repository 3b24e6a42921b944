#pragma once
// The binary collision rule for rough inelastic spheres (Walton model, docs/model.md), for a pair of
// free particles and for a particle against an infinitely massive surface (wall or glued sphere).
#include "physics/contact_law.hpp"
#include "physics/particle.hpp"

namespace shearcell {

struct CollisionResult {
  Vec3 impulse = Vec3::Zero();  // impulse on particle 1 (m1 * dv1)
  double dissipated = 0.0;      // kinetic energy lost, >= 0
  double e = 1.0;               // normal restitution used
  double beta = -1.0;           // tangential restitution used
  bool sliding = false;
  double vn = 0.0;              // normal contact velocity before (v_c . n; < 0 approaching)
};

// Pair collision. n = (r1 - r2)/|r1 - r2| (from 2 to 1). Velocities and spins of both change.
// `elastic_tc` forces a dissipation-free collision (TC model).
CollisionResult collide_pair(Particle& p1, Particle& p2, const Vec3& n, const ContactLaw& law,
                             bool elastic_tc = false);

// Particle against an infinitely massive body. n points from the body into the particle's
// centre; u is the body's surface velocity at the contact point.
CollisionResult collide_with_surface(Particle& p, const Vec3& n, const Vec3& u,
                                     const ContactLaw& law, bool elastic_tc = false);

// Elastic smooth spheres, the lean path of the periodic validation scene: only the normal
// impulse, no spin. Returns the impulse on particle 1.
inline Vec3 collide_pair_elastic_smooth(Particle& p1, Particle& p2, const Vec3& n) {
  const double vn = (p1.v - p2.v).dot(n);
  const double inv_m = 1.0 / (p1.mass + p2.mass);
  const Vec3 dv = 2.0 * vn * n;
  const Vec3 j = -(p1.mass * p2.mass * inv_m) * dv;
  p1.v -= p2.mass * inv_m * dv;
  p2.v += p1.mass * inv_m * dv;
  return j;
}

}  // namespace shearcell
