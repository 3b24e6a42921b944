#pragma once
// The unit system of shearcell, in one place (docs/model.md).
//   length : the mean particle diameter <d> = 1
//   time   : seconds
//   mass   : solid density rho_s = 1, so a sphere of diameter d has m = (pi/6) d^3
// Stresses therefore come out in rho_s <d>^2 / s^2, energies in rho_s <d>^5 / s^2.
#include <numbers>

namespace shearcell::units {

inline constexpr double pi = std::numbers::pi;
inline constexpr double mean_diameter = 1.0;   // <d>
inline constexpr double solid_density = 1.0;   // rho_s

// Mass of a sphere of diameter d (in <d>) of the solid material.
constexpr double sphere_mass(double d) { return pi / 6.0 * solid_density * d * d * d; }
// Volume of a sphere of diameter d.
constexpr double sphere_volume(double d) { return pi / 6.0 * d * d * d; }
// Volume of n spheres whose mean cubed diameter is d3: n (pi/6) <d^3> (the expected solid volume).
constexpr double spheres_volume(double n, double d3) { return n * pi / 6.0 * d3; }
// Area of the annulus R_i <= rho <= R_o (the cell's cross-section, a radial profile bin's).
constexpr double annulus_area(double r_inner, double r_outer) { return pi * (r_outer * r_outer - r_inner * r_inner); }
// Moment of inertia of a homogeneous sphere: I = m d^2 / 10.
constexpr double sphere_inertia(double m, double d) { return m * d * d / 10.0; }

}  // namespace shearcell::units
