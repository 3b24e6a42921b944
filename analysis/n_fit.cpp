#include "analysis/n_fit.hpp"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_min.h>
#include <gsl/gsl_sf_gamma.h>
#include <gsl/gsl_sf_psi.h>

#include <cmath>
#include <functional>
#include <vector>

#include "analysis/gsl_quiet.hpp"
#include "core/error.hpp"

namespace shearcell::analysis {

namespace {

// The fit parameter is u = ln k = ln(n + 1), so any real u is a valid n > -1 and the scan is even.
constexpr double u_min = -4.6;  // n = -0.99
constexpr double u_max = 7.0;   // n ~ 1100

double minimise(const std::function<double(double)>& f) {
  // Scan on a grid for a bracket, then polish with GSL's Brent minimiser.
  constexpr int grid = 240;
  std::vector<double> u(grid + 1), fu(grid + 1);
  int best = 0;
  for (int i = 0; i <= grid; ++i) {
    u[i] = u_min + (u_max - u_min) * i / grid;
    fu[i] = f(u[i]);
    if (std::isfinite(fu[i]) && (!std::isfinite(fu[best]) || fu[i] < fu[best])) best = i;
  }
  if (best == 0 || best == grid) return u[best];
  gsl_function F;
  F.function = [](double x, void* p) { return (*static_cast<const std::function<double(double)>*>(p))(x); };
  F.params = const_cast<std::function<double(double)>*>(&f);
  gsl_min_fminimizer* s = gsl_min_fminimizer_alloc(gsl_min_fminimizer_brent);
  double x = u[best];
  if (gsl_min_fminimizer_set_with_values(s, &F, u[best], fu[best], u[best - 1], fu[best - 1], u[best + 1],
                                         fu[best + 1]) == GSL_SUCCESS) {
    for (int it = 0; it < 200; ++it) {
      if (gsl_min_fminimizer_iterate(s) != GSL_SUCCESS) break;
      x = gsl_min_fminimizer_x_minimum(s);
      if (gsl_min_test_interval(gsl_min_fminimizer_x_lower(s), gsl_min_fminimizer_x_upper(s), 1e-12, 0.0) ==
          GSL_SUCCESS)
        break;
    }
  }
  gsl_min_fminimizer_free(s);
  return x;
}

void fill_derived(NFit& f) {
  const double k = f.n + 1.0;
  f.sigma0 = f.mean_nz / k;
  f.c = std::exp(-gsl_sf_lngamma(k) - k * std::log(f.sigma0));
  const double w2 = f.sigma0 + f.mean_nz - 1.0;
  f.predicted_width = w2 >= 0.0 ? std::sqrt(w2) : std::nan("");
}

// Mean over [a, b] of the pinned-mean Gamma density of shape k.
double bin_average(double a, double b, double k, double mean) {
  const double theta = mean / k;
  const double pa = a > 0.0 ? gsl_sf_gamma_inc_P(k, a / theta) : 0.0;
  const double pb = b > 0.0 ? gsl_sf_gamma_inc_P(k, b / theta) : 0.0;
  return (pb - pa) / (b - a);
}

}  // namespace

double nfit_density(double s, double n, double mean_nz) {
  const GslQuiet quiet;
  if (!(s > 0.0)) return 0.0;
  const double k = n + 1.0, sigma0 = mean_nz / k;
  return std::exp(-gsl_sf_lngamma(k) - k * std::log(sigma0) + n * std::log(s) - s / sigma0);
}

NFit fit_n_mle(std::span<const double> values) {
  const GslQuiet quiet;
  double sum = 0.0, sum_log = 0.0;
  std::uint64_t n = 0;
  for (double v : values) {
    if (!(v > 0.0) || !std::isfinite(v)) continue;
    sum += v;
    sum_log += std::log(v);
    ++n;
  }
  if (n < 2) throw InputError("n-fit: " + std::to_string(n) + " positive stress values; need at least 2");
  NFit f;
  f.method = "mle";
  f.n_samples = n;
  f.mean_nz = sum / static_cast<double>(n);
  const double mean_log = sum_log / static_cast<double>(n);
  const double lnm = std::log(f.mean_nz);
  // -log L / N as a function of u = ln k.
  const std::function<double(double)> nll = [&](double u) {
    const double k = std::exp(u);
    return gsl_sf_lngamma(k) + k * (lnm - u) - (k - 1.0) * mean_log + k;
  };
  const double u = minimise(nll);
  const double k = std::exp(u);
  f.n = k - 1.0;
  f.objective = nll(u);
  const double info = static_cast<double>(n) * (gsl_sf_psi_1(k) - 1.0 / k);
  f.n_error = info > 0.0 ? 1.0 / std::sqrt(info) : std::nan("");
  fill_derived(f);
  return f;
}

NFit fit_n_lsq(const Histogram& h, double mean_nz, std::uint64_t n_samples) {
  const GslQuiet quiet;
  const std::size_t bins = h.counts.size();
  if (bins < 3) throw InputError("n-fit (lsq): " + std::to_string(bins) + " histogram bins; need at least 3");
  if (!(mean_nz > 0.0)) throw InputError("n-fit (lsq): <sigma~>_nz must be > 0");
  NFit f;
  f.method = "lsq";
  f.n_samples = n_samples;
  f.mean_nz = mean_nz;
  const auto ssr_at = [&](double k) {
    double ssr = 0.0;
    for (std::size_t b = 0; b < bins; ++b) {
      const double r = h.density[b] - bin_average(h.edges[b], h.edges[b + 1], k, mean_nz);
      ssr += r * r;
    }
    return ssr;
  };
  const std::function<double(double)> obj = [&](double u) { return ssr_at(std::exp(u)); };
  const double u = minimise(obj);
  const double k = std::exp(u);
  f.n = k - 1.0;
  f.objective = ssr_at(k);
  // Gauss-Newton curvature: J_b = d model_b / dn by central differences in n.
  const double step = 1e-4 * std::max(1.0, k);
  double jtj = 0.0;
  for (std::size_t b = 0; b < bins; ++b) {
    const double a = h.edges[b], c = h.edges[b + 1];
    const double d = (bin_average(a, c, k + step, mean_nz) - bin_average(a, c, k - step, mean_nz)) / (2.0 * step);
    jtj += d * d;
  }
  const double s2 = f.objective / static_cast<double>(bins - 1);
  f.n_error = jtj > 0.0 ? std::sqrt(s2 / jtj) : std::nan("");
  fill_derived(f);
  return f;
}

}  // namespace shearcell::analysis
