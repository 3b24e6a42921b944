#pragma once
// The one path of a glued particle (docs/model.md, Glued particles): its centre rides on the top
// wall, rotating about +y with the wall's angular velocity Omega. The centre at time t is its
// centre at t = 0 rotated by Omega t, the angle reduced in long double (accurate at large t); the
// contact searches follow the path from a sphere's centre at the particle's time in their own
// local time s, by the angle Omega s. Every place that needs a glued centre (the engine's
// predictions and collisions, the contact function, a new run continuing another's state, the
// tests' references) takes it from here.
#include "core/vec.hpp"
#include "physics/rotation.hpp"
#include "physics/surface_contact.hpp"

namespace shearcell {

struct GluedPath {
  double omega = 0.0;  // Omega_top (rad/s)

  // The wall's rotation angle at time t, reduced to [0, 2 pi).
  double angle(double t) const { return reduced_phase(omega, t, 0.0); }
  // The turn of the wall at time t (its cosine and sine, for many spheres at one time).
  Turn turn_at(double t) const { return Turn(angle(t)); }
  // The centre at time t of the sphere whose centre at t = 0 is c0.
  Vec3 centre(const Vec3& c0, double t) const { return turn_at(t).apply(c0); }
  // The centre s after a time at which it was at `from` (the searches' local time).
  Vec3 advance(const Vec3& from, double s) const { return rotate_about_y(from, omega * s); }
  // Where the sphere at c now was at t = 0 of a wall that has turned by angle(t): the inverse of
  // centre() (a state carried from one run's clock to another's).
  Vec3 origin(const Vec3& c, double t) const { return rotate_about_y(c, -angle(t)); }
  Vec3 velocity(const Vec3& c) const { return rotating_surface_velocity(omega, c); }
};

}  // namespace shearcell
