#pragma once
// Restitution laws of docs/model.md: velocity-dependent normal restitution (Bizon et al. 1998) and
// Walton's tangential restitution with the sliding/rolling switch.
#include <cmath>

#include "physics/cell_model.hpp"

namespace shearcell {

// A surface's material with the constant B = (1 - eps) v0^(-3/4) precomputed.
struct ContactLaw {
  double epsilon = 1.0, mu = 0.0, beta0 = -1.0, v0 = 100.0, B = 0.0;

  ContactLaw() = default;
  explicit ContactLaw(const Material& m)
      : epsilon(m.epsilon), mu(m.mu), beta0(m.beta0), v0(m.v0),
        B((1.0 - m.epsilon) * std::pow(m.v0, -0.75)) {}

  bool elastic_smooth() const { return epsilon == 1.0 && mu == 0.0; }

  // e(v_n) = 1 - B |v_n|^(3/4) below v0, eps above; continuous at v0.
  double normal_restitution(double vn_abs) const {
    if (B == 0.0) return epsilon;
    return vn_abs < v0 ? 1.0 - B * std::pow(vn_abs, 0.75) : epsilon;
  }
  // beta = beta_slide = -1 + mu (1+e) (7/2) |v_n|/|v_t| when below beta0 (sliding), else beta0.
  // Returns -1 (no tangential impulse) when |v_t| = 0. `sliding` tells which branch applied.
  double tangential_restitution(double e, double vn_abs, double vt_abs, bool* sliding) const {
    if (!(vt_abs > 0.0)) {
      if (sliding) *sliding = false;
      return -1.0;
    }
    const double beta_slide = -1.0 + mu * (1.0 + e) * 3.5 * vn_abs / vt_abs;
    const bool slide = beta_slide < beta0;
    if (sliding) *sliding = slide;
    return slide ? beta_slide : beta0;
  }
};

}  // namespace shearcell
