#include "physics/contact_functions.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "physics/bottom_motion.hpp"

namespace shearcell {

namespace {

constexpr long double two_pi_l = 2.0L * std::numbers::pi_v<long double>;

// Bisection of a sign change fa > 0 >= fb on [a, b] down to adjacent long doubles.
template <class G>
long double bisect(const G& g, long double a, long double b) {
  for (int i = 0; i < 200; ++i) {
    const long double m = 0.5L * (a + b);
    if (!(m > a && m < b)) break;
    if (g(m) > 0.0L)
      a = m;
    else
      b = m;
  }
  return b;
}

}  // namespace

double reduced_phase(double omega, double t, double phi) {
  long double x = std::fmod(static_cast<long double>(omega) * t + phi, two_pi_l);
  if (x < 0.0L) x += two_pi_l;
  return static_cast<double>(x);
}

// ---------------------------------------------------------------------------------------------
// Oscillating plane

OscillatingPlaneGap::OscillatingPlaneGap(double y0, double vy, double radius, double amplitude,
                                         double angular_frequency, double phase0)
    : y0_(y0),
      vy_(vy),
      radius_(radius),
      amplitude_(amplitude),
      omega_(angular_frequency),
      phase0_(phase0) {}

GapSample OscillatingPlaneGap::operator()(double s) const {
  const double psi = omega_ * s + phase0_;
  const Oscillation wall{amplitude_, omega_, 0.0};
  return {y0_ + vy_ * s - wall.height_at_phase(psi) - radius_, vy_ - wall.velocity_at_phase(psi)};
}

GapBounds OscillatingPlaneGap::bounds() const {
  const double aw = std::abs(amplitude_ * omega_);
  return {std::abs(vy_) + aw, aw * std::abs(omega_)};
}

double OscillatingPlaneGap::wall_height(double s) const {
  return Oscillation{amplitude_, omega_, 0.0}.height_at_phase(omega_ * s + phase0_);
}

double OscillatingPlaneGap::wall_velocity(double s) const {
  return Oscillation{amplitude_, omega_, 0.0}.velocity_at_phase(omega_ * s + phase0_);
}

long double OscillatingPlaneGap::reference_gap(long double s) const {
  return static_cast<long double>(y0_) + static_cast<long double>(vy_) * s -
         static_cast<long double>(amplitude_) *
             std::sin(static_cast<long double>(omega_) * s + phase0_) -
         radius_;
}

std::optional<long double> OscillatingPlaneGap::reference_earliest_root(long double s_lo,
                                                                        long double s_hi) const {
  const long double A = amplitude_, w = omega_, vy = vy_, p0 = phase0_;
  auto slope = [&](long double s) { return vy - A * w * std::cos(w * s + p0); };
  std::vector<long double> cuts{s_lo};
  const long double aw = A * w;
  if (aw > 0.0L && std::abs(vy) < aw) {
    // f' = 0 where psi = omega s + phase0 = +-psi_c + 2 pi k.
    const long double psi_c = std::acos(vy / aw);
    const long double psi_lo = w * s_lo + p0, psi_hi = w * s_hi + p0;
    const long double k_lo = std::floor((psi_lo - psi_c) / two_pi_l) - 1.0L;
    for (long double k = k_lo; k * two_pi_l - psi_c <= psi_hi; k += 1.0L) {
      for (long double psi : {k * two_pi_l - psi_c, k * two_pi_l + psi_c}) {
        const long double s = (psi - p0) / w;
        if (s > s_lo && s < s_hi) cuts.push_back(s);
      }
    }
    std::sort(cuts.begin(), cuts.end());
  }
  cuts.push_back(s_hi);
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
    const long double a = cuts[i], b = cuts[i + 1];
    if (!(slope(0.5L * (a + b)) < 0.0L)) continue;  // f not decreasing on this piece
    if (reference_gap(a) <= 0.0L) return a;
    if (reference_gap(b) <= 0.0L)
      return bisect([&](long double s) { return reference_gap(s); }, a, b);
  }
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------------
// Glued sphere

GluedSphereGap::GluedSphereGap(const Vec3& r0, const Vec3& v, const Vec3& c0, double omega,
                               double contact_distance)
    : r0_(r0),
      v_(v),
      c0_(c0),
      omega_(omega),
      sigma_(contact_distance),
      glued_radius_(std::hypot(c0.x(), c0.z())) {
  const double vh = std::hypot(v.x(), v.z()) + std::abs(omega) * glued_radius_;
  speed_bound_ = std::sqrt(v.y() * v.y() + vh * vh);
}

GapSample GluedSphereGap::operator()(double s) const {
  const Vec3 c = glued_centre(s);
  const Vec3 dr = r0_ + v_ * s - c;
  const Vec3 dv = v_ - rotating_surface_velocity(omega_, c);
  const double D = dr.norm();
  return {D - sigma_, dr.dot(dv) / D};
}

GapBounds GluedSphereGap::bounds() const { return {speed_bound_, omega_ * omega_ * glued_radius_}; }

double GluedSphereGap::curvature_upper_bound() const {
  return speed_bound_ * speed_bound_ / sigma_ + omega_ * omega_ * glued_radius_;
}

GluedSphereGap::Polar GluedSphereGap::reference_polar() const {
  return {std::hypot(static_cast<long double>(c0_.x()), static_cast<long double>(c0_.z())),
          std::atan2(static_cast<long double>(c0_.z()), static_cast<long double>(c0_.x()))};
}

long double GluedSphereGap::reference_gap_squared(long double s) const {
  return reference_gap_squared(s, reference_polar());
}

long double GluedSphereGap::reference_gap_squared(long double s, const Polar& c0) const {
  const long double R = c0.radius;
  const long double theta = c0.theta0 - static_cast<long double>(omega_) * s;
  const long double dx = r0_.x() + v_.x() * s - R * std::cos(theta);
  const long double dy = r0_.y() + v_.y() * s - static_cast<long double>(c0_.y());
  const long double dz = r0_.z() + v_.z() * s - R * std::sin(theta);
  const long double sig = sigma_;
  return dx * dx + dy * dy + dz * dz - sig * sig;
}

long double GluedSphereGap::reference_gap(long double s) const {
  const long double F = reference_gap_squared(s), sig = sigma_;
  return F / (std::sqrt(F + sig * sig) + sig);
}

GluedSphereGap::Reference GluedSphereGap::reference_earliest_root(long double s_lo,
                                                                  long double s_hi) const {
  const long double V = speed_bound_, W = omega_, R = glued_radius_;
  const Polar polar = reference_polar();
  const long double D_max =
      std::sqrt(reference_gap_squared(s_lo, polar) + static_cast<long double>(sigma_) * sigma_) +
      V * (s_hi - s_lo);
  const long double M = 2.0L * V * V + 2.0L * D_max * W * W * R;
  const long double resolution = 1e-16L;  // in F = |dr|^2 - sigma^2
  const long double w_min = M > 0.0L ? std::sqrt(8.0L * resolution / M) : (s_hi - s_lo);
  auto F = [&](long double s) { return reference_gap_squared(s, polar); };

  Reference out;
  // Depth-first over [a, b] in time order; F(a) > 0 on entry except possibly at s_lo.
  auto search = [&](auto&& self, long double a, long double b, long double Fa,
                    long double Fb) -> std::optional<long double> {
    if (Fa <= 0.0L) return a;
    if (std::min(Fa, Fb) > M * (b - a) * (b - a) / 8.0L) return std::nullopt;
    if (b - a <= w_min) {
      if (Fb <= 0.0L) return bisect(F, a, b);
      out.ambiguous = true;
      return std::nullopt;
    }
    const long double m = 0.5L * (a + b);
    const long double Fm = F(m);
    if (auto r = self(self, a, m, Fa, Fm)) return r;
    return self(self, m, b, Fm, Fb);
  };
  out.root = search(search, s_lo, s_hi, F(s_lo), F(s_hi));
  return out;
}

}  // namespace shearcell
