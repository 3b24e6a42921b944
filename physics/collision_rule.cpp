#include "physics/collision_rule.hpp"

#include <cmath>

namespace shearcell {

namespace {

// The common part: from the contact velocity vc and the normal, the restitutions, the velocity
// jump dV = (1+e) v_n + (2/7)(1+beta) v_t and the spin jump dW = (10/7)(1+beta) n x v_t.
struct Jumps {
  Vec3 dV, dW;
  CollisionResult r;
};

Jumps contact_jumps(const Vec3& vc, const Vec3& n, double reduced_mass, const ContactLaw& law,
                    bool elastic_tc) {
  Jumps out;
  const double vn_signed = vc.dot(n);
  const Vec3 vn = vn_signed * n;
  const Vec3 vt = vc - vn;
  const double vn_abs = std::abs(vn_signed);
  const double vt_abs = vt.norm();
  double e, beta;
  bool sliding = false;
  if (elastic_tc) {
    e = 1.0;
    beta = -1.0;
  } else {
    e = law.normal_restitution(vn_abs);
    beta = law.tangential_restitution(e, vn_abs, vt_abs, &sliding);
  }
  out.dV = (1.0 + e) * vn + (2.0 / 7.0) * (1.0 + beta) * vt;
  out.dW = (10.0 / 7.0) * (1.0 + beta) * n.cross(vt);
  out.r.e = e;
  out.r.beta = beta;
  out.r.sliding = sliding;
  out.r.vn = vn_signed;
  out.r.dissipated = 0.5 * reduced_mass *
                     ((1.0 - e * e) * vn_abs * vn_abs + (2.0 / 7.0) * (1.0 - beta * beta) * vt_abs * vt_abs);
  return out;
}

}  // namespace

CollisionResult collide_pair(Particle& p1, Particle& p2, const Vec3& n, const ContactLaw& law,
                             bool elastic_tc) {
  const Vec3 vc = p1.v - p2.v - (p1.radius * p1.w + p2.radius * p2.w).cross(n);
  const double msum = p1.mass + p2.mass;
  const double f1 = p2.mass / msum, f2 = p1.mass / msum;
  Jumps j = contact_jumps(vc, n, p1.mass * p2.mass / msum, law, elastic_tc);
  p1.v -= f1 * j.dV;
  p2.v += f2 * j.dV;
  p1.w += f1 / (2.0 * p1.radius) * j.dW;
  p2.w += f2 / (2.0 * p2.radius) * j.dW;
  j.r.impulse = -(p1.mass * f1) * j.dV;
  return j.r;
}

CollisionResult collide_with_surface(Particle& p, const Vec3& n, const Vec3& u,
                                     const ContactLaw& law, bool elastic_tc) {
  const Vec3 vc = p.v - u - p.radius * p.w.cross(n);
  Jumps j = contact_jumps(vc, n, p.mass, law, elastic_tc);
  p.v -= j.dV;
  p.w += j.dW / (2.0 * p.radius);
  j.r.impulse = -p.mass * j.dV;
  return j.r;
}

}  // namespace shearcell
