#include "physics/glued_particles.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include "core/error.hpp"
#include "core/units.hpp"
#include "physics/contact_functions.hpp"
#include "physics/resolved_gap.hpp"

namespace shearcell {

namespace {

constexpr double two_pi = 2.0 * units::pi;

// The search window of a particle (see the header); false when there is nothing to search.
bool search_window(const Particle& p, double t_in, double t_out, double now, double zone,
                   double slab, double* lo_out, double* hi_out, double* horizon) {
  const double vy = p.v.y();
  double lo = std::max(p.t, t_in), hi = t_out;
  if (vy > 0.0) lo = std::max(lo, p.t + (zone - p.r.y()) / vy);
  else if (vy < 0.0) hi = std::min(hi, p.t + (zone - p.r.y()) / vy);
  else if (!(p.r.y() > zone)) return false;
  if (!(hi >= lo)) return false;
  if (std::isfinite(slab)) {
    const double ref = std::max(now, lo);
    double m = std::floor(ref / slab);
    if (m * slab > ref) m -= 1.0;
    if ((m + 1.0) * slab <= ref) m += 1.0;
    lo = std::max(lo, m * slab);
    const double end = (m + 1.0) * slab;
    if (hi > end) {
      hi = end;
      *horizon = end;
    }
    if (!(hi >= lo)) return false;  // out of the zone before now
  }
  if (!std::isfinite(hi)) hi = lo;  // at rest under a resting wall: nothing will change
  *lo_out = lo;
  *hi_out = hi;
  return true;
}

}  // namespace


GluedSpheres::GluedSpheres(std::vector<GluedParticle> glued, double omega_top, double y_top,
                           double r_inner, double free_radius_max, double tolerance)
    : glued_(std::move(glued)), omega_(omega_top), y_top_(y_top), tolerance_(tolerance) {
  const std::size_t n = glued_.size();
  rho_.resize(n);
  std::vector<double> theta(n);
  for (std::size_t g = 0; g < n; ++g) {
    const Vec3& c = glued_[g].c0;
    rho_[g] = std::hypot(c.x(), c.z());
    double th = std::atan2(c.z(), c.x());
    if (th < 0.0) th += two_pi;
    if (th >= two_pi) th = 0.0;
    theta[g] = th;
    max_radius_ = std::max(max_radius_, glued_[g].radius);
  }
  order_.resize(n);
  std::iota(order_.begin(), order_.end(), 0);
  std::stable_sort(order_.begin(), order_.end(),
                   [&](std::int32_t a, std::int32_t b) { return theta[a] < theta[b]; });
  angle_.resize(n);
  for (std::size_t k = 0; k < n; ++k) angle_[k] = theta[order_[k]];
  const double sigma_max = free_radius_max + max_radius_;
  const double x = r_inner > 0.0 ? sigma_max / (2.0 * r_inner) : 1.0;
  half_width_ = x >= 1.0 ? units::pi : 2.0 * std::asin(x) + 1e-9;
  if (omega_ != 0.0) slab_ = 1.0 / std::abs(omega_);
}

GluedPrediction GluedSpheres::predict(const Particle& p, double t_in, double t_out, double now) const {
  GluedPrediction out;
  if (glued_.empty()) return out;
  double lo, hi;
  if (!search_window(p, t_in, t_out, now, y_top_ - p.radius - max_radius_, slab_, &lo, &hi, &out.horizon))
    return out;
  const Vec3 ra = p.r + p.v * (lo - p.t), rb = p.r + p.v * (hi - p.t);
  const double y_max = std::max(ra.y(), rb.y());
  // Radii the segment covers: the largest at an end, the smallest at the closest approach.
  const double dx = rb.x() - ra.x(), dz = rb.z() - ra.z();
  const double dd = dx * dx + dz * dz;
  const double u = dd > 0.0 ? std::clamp(-(ra.x() * dx + ra.z() * dz) / dd, 0.0, 1.0) : 0.0;
  const double rho_min = std::hypot(ra.x() + u * dx, ra.z() + u * dz);
  const double rho_max = std::max(std::hypot(ra.x(), ra.z()), std::hypot(rb.x(), rb.z()));
  // Rotating-frame azimuths the particle sweeps, widened by the contact half-width.
  const double theta_a = std::atan2(ra.z(), ra.x());
  const double dtheta = std::remainder(std::atan2(rb.z(), rb.x()) - theta_a, two_pi);
  const double sweep = omega_ * (hi - lo);
  const double psi_a = reduced_phase(omega_, lo, theta_a);
  const double off_lo = std::min(0.0, dtheta) + std::min(0.0, sweep) - half_width_;
  const double off_hi = std::max(0.0, dtheta) + std::max(0.0, sweep) + half_width_;

  const GluedPath path{omega_};
  const Turn turn = path.turn_at(p.t);  // the wall's rotation at the particle's t
  const double v_scale = p.v.cwiseAbs().maxCoeff();
  auto consider = [&](std::int32_t g) {
    const GluedParticle& s = glued_[g];
    const double sigma = p.radius + s.radius;
    if (rho_[g] < rho_min - sigma || rho_[g] > rho_max + sigma || y_max < y_top_ - sigma) return;
    const Vec3 c = turn.apply(s.c0);
    const GluedSphereGap gap(p.r, p.v, c, omega_, sigma);
    const double end = out.index < 0 ? hi : out.t;
    const auto root = earliest_resolved_contact(gap, v_scale + std::abs(omega_) * rho_[g], lo - p.t,
                                                end - p.t, tolerance_);
    if (root && (out.index < 0 || p.t + *root < out.t)) {
      out.t = p.t + *root;
      out.index = g;
    }
  };
  const std::size_t n = angle_.size();
  if (off_hi - off_lo >= two_pi) {
    // The whole ring, from the particle's own angle in the direction the rotation sweeps.
    const std::size_t k0 = static_cast<std::size_t>(std::lower_bound(angle_.begin(), angle_.end(), psi_a) - angle_.begin());
    for (std::size_t j = 0; j < n; ++j)
      consider(order_[omega_ >= 0.0 ? (k0 + j) % n : (k0 + n - 1 - j) % n]);
    return out;
  }
  double a0 = std::fmod(psi_a + off_lo, two_pi);
  if (a0 < 0.0) a0 += two_pi;
  const double a1 = a0 + (off_hi - off_lo);  // < a0 + 2 pi
  // Indices [k_lo, n) and, past 2 pi, [0, k_wrap).
  const std::size_t k_lo = static_cast<std::size_t>(std::lower_bound(angle_.begin(), angle_.end(), a0) - angle_.begin());
  const std::size_t k_hi = static_cast<std::size_t>(std::upper_bound(angle_.begin(), angle_.end(), a1) - angle_.begin());
  const std::size_t k_wrap = a1 >= two_pi
      ? static_cast<std::size_t>(std::upper_bound(angle_.begin(), angle_.end(), a1 - two_pi) - angle_.begin())
      : 0;
  if (omega_ >= 0.0) {
    for (std::size_t k = k_lo; k < k_hi; ++k) consider(order_[k]);
    for (std::size_t k = 0; k < std::min(k_wrap, k_lo); ++k) consider(order_[k]);
  } else {
    for (std::size_t k = std::min(k_wrap, k_lo); k-- > 0;) consider(order_[k]);
    for (std::size_t k = k_hi; k-- > k_lo;) consider(order_[k]);
  }
  return out;
}

GluedPrediction GluedSpheres::predict_brute_force(const Particle& p, double t_in, double t_out,
                                                  double now) const {
  GluedPrediction out;
  double lo, hi;
  if (!search_window(p, t_in, t_out, now, y_top_ - p.radius - max_radius_, slab_, &lo, &hi, &out.horizon))
    return out;
  const GluedPath path{omega_};
  for (std::size_t g = 0; g < glued_.size(); ++g) {
    const GluedSphereGap gap(p.r, p.v, path.centre(glued_[g].c0, p.t), omega_,
                             p.radius + glued_[g].radius);
    const auto root = earliest_resolved_contact(gap, p.v.cwiseAbs().maxCoeff() + std::abs(omega_) * rho_[g],
                                                lo - p.t, hi - p.t, tolerance_);
    if (root && (out.index < 0 || p.t + *root < out.t)) {
      out.t = p.t + *root;
      out.index = static_cast<std::int32_t>(g);
    }
  }
  return out;
}

}  // namespace shearcell
