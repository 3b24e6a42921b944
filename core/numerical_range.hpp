#pragma once
// The range of numbers in which the engine keeps its invariants (docs/reliability.md, "Numerical range"): every
// contact, pair overlap and wall penetration within 1e-9 <d>. Inputs whose derived quantities
// leave this range are refused before the packing (engine/scene/config.cpp, scene.cpp).
#include <cmath>
#include <limits>

namespace shearcell::numerical_range {

// The contact invariant, <d>.
inline constexpr double contact_resolution = 1e-9;

// Coordinates below 2^23 <d> are resolved to ulp(x) <= 2^-30 = 9.3e-10 <d>; from 2^23 on a
// position rounds by ulp/2 >= 9.3e-10 <d> and the invariant cannot hold.
inline constexpr double max_coordinate = 8388608.0;  // 2^23 <d>

// The fastest speed a scene may have, <d>/s: the engine squares speeds (energies, the pair
// discriminant b^2 - a c with separations up to 2^23 <d>, sums over particles and events) and
// forms accelerations (A omega^2, Omega^2 R), which stay far inside the doubles' 1.8e308 below it.
inline constexpr double max_speed = 1e100;
inline constexpr double max_acceleration = max_speed * max_speed;  // <d>/s^2

// Contact times p.t + s round to ulp(t), and particle and wall are both evaluated at the rounded
// time, so a contact is placed to ulp(t) V at speed V (measured: docs/reliability.md, "Numerical range"). The
// first time from which ulp(t) V exceeds contact_resolution: 2^(k + 53) with
// k = floor(log2(contact_resolution / V)), since ulp(t) = 2^(floor(log2 t) - 52); +inf for V = 0.
inline double precise_until(double speed) {
  const double x = contact_resolution / speed;
  if (!(speed > 0.0) || !std::isfinite(x)) return std::numeric_limits<double>::infinity();
  if (!(x > 0.0)) return 0.0;  // a speed of ~1e300 or more: no time is precise
  int e = 0;
  std::frexp(x, &e);  // = m 2^e, m in [0.5, 1): floor(log2) = e - 1
  return std::ldexp(1.0, e - 1 + 53);
}

// ulp(t) of a normal positive double.
inline double ulp(double t) { return std::nextafter(t, std::numeric_limits<double>::infinity()) - t; }

}  // namespace shearcell::numerical_range
