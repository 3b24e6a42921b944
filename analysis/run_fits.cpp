#include "analysis/run_fits.hpp"

#include <gsl/gsl_blas.h>
#include <gsl/gsl_fit.h>
#include <gsl/gsl_multifit_nlinear.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>
#include <vector>

#include "analysis/gsl_quiet.hpp"
#include "core/error.hpp"
#include "core/units.hpp"

namespace shearcell::analysis {

namespace {

void check_sizes(std::span<const double> x, std::span<const double> y, std::size_t min, const char* what) {
  if (x.size() != y.size()) throw InputError(std::string(what) + ": x and y differ in length");
  if (x.size() < min)
    throw InputError(std::string(what) + ": " + std::to_string(x.size()) + " points; need at least " +
                     std::to_string(min));
  // A slope needs two abscissae: runs that all share x (the same V, say) leave every fit undefined.
  if (std::adjacent_find(x.begin(), x.end(), std::not_equal_to<>()) == x.end()) {
    std::ostringstream s;
    s.precision(6);
    s << what << ": every point has x = " << x.front()
      << "; the fit needs runs at two or more different values (of V, or of the --x key)";
    throw InputError(s.str());
  }
}

struct TransitionData {
  std::span<const double> mu, t;
};

int transition_f(const gsl_vector* p, void* data, gsl_vector* f) {
  const auto* d = static_cast<const TransitionData*>(data);
  const double a = gsl_vector_get(p, 0), mc = gsl_vector_get(p, 1);
  for (std::size_t i = 0; i < d->mu.size(); ++i) {
    const double u = d->mu[i] - mc;
    gsl_vector_set(f, i, std::log(a / (u * u)) - std::log(d->t[i]));
  }
  return GSL_SUCCESS;
}

int transition_df(const gsl_vector* p, void* data, gsl_matrix* J) {
  const auto* d = static_cast<const TransitionData*>(data);
  const double a = gsl_vector_get(p, 0), mc = gsl_vector_get(p, 1);
  for (std::size_t i = 0; i < d->mu.size(); ++i) {
    const double u = d->mu[i] - mc;
    gsl_matrix_set(J, i, 0, 1.0 / a);
    gsl_matrix_set(J, i, 1, 2.0 / u);
  }
  return GSL_SUCCESS;
}

}  // namespace

PowerLawFit fit_power_law(std::span<const double> x, std::span<const double> y) {
  check_sizes(x, y, 3, "power-law fit");
  std::vector<double> lx, ly;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(x[i] > 0.0) || !(y[i] > 0.0)) {
      std::ostringstream s;
      s << "power-law fit: point " << i << " (x = " << x[i] << ", y = " << y[i] << "): both must be > 0";
      throw InputError(s.str());
    }
    lx.push_back(std::log(x[i]));
    ly.push_back(std::log(y[i]));
  }
  const GslQuiet quiet;
  double c0, c1, cov00, cov01, cov11, sumsq;
  gsl_fit_linear(lx.data(), 1, ly.data(), 1, lx.size(), &c0, &c1, &cov00, &cov01, &cov11, &sumsq);
  // gsl_fit_linear already scales its covariance by the residual scatter (unknown errors on y).
  PowerLawFit f;
  f.n = lx.size();
  f.a = std::exp(c0);
  f.a_error = f.a * std::sqrt(cov00);
  f.b = c1;
  f.b_error = std::sqrt(cov11);
  f.cov_lna_b = cov01;
  f.chi2 = sumsq;
  return f;
}

TransitionFit fit_transition(std::span<const double> mu, std::span<const double> t_c) {
  check_sizes(mu, t_c, 3, "transition fit");
  std::vector<double> m(mu.begin(), mu.end()), r;
  for (std::size_t i = 0; i < t_c.size(); ++i) {
    if (!(t_c[i] > 0.0)) {
      std::ostringstream s;
      s << "transition fit: t_c[" << i << "] = " << t_c[i] << ": must be > 0";
      throw InputError(s.str());
    }
    r.push_back(1.0 / std::sqrt(t_c[i]));
  }
  const GslQuiet quiet;
  // Start: 1/sqrt(t_c) = (mu - mu_c)/sqrt(a) is linear in mu.
  double c0, c1, cov00, cov01, cov11, sumsq;
  gsl_fit_linear(m.data(), 1, r.data(), 1, m.size(), &c0, &c1, &cov00, &cov01, &cov11, &sumsq);
  double a0 = c1 > 0.0 ? 1.0 / (c1 * c1) : 1.0;
  double mc0 = c1 > 0.0 ? -c0 / c1 : *std::min_element(m.begin(), m.end()) - 0.1;
  mc0 = std::min(mc0, *std::min_element(m.begin(), m.end()) - 1e-6);

  TransitionData data{mu, t_c};
  gsl_multifit_nlinear_fdf fdf;
  fdf.f = transition_f;
  fdf.df = transition_df;
  fdf.fvv = nullptr;
  fdf.n = mu.size();
  fdf.p = 2;
  fdf.params = &data;
  gsl_multifit_nlinear_parameters params = gsl_multifit_nlinear_default_parameters();
  gsl_multifit_nlinear_workspace* w =
      gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &params, mu.size(), 2);
  double p0[2] = {a0, mc0};
  gsl_vector_view x0 = gsl_vector_view_array(p0, 2);
  gsl_multifit_nlinear_init(&x0.vector, &fdf, w);
  int info = 0;
  const int status = gsl_multifit_nlinear_driver(500, 1e-12, 1e-12, 1e-12, nullptr, nullptr, &info, w);
  gsl_matrix* J = gsl_multifit_nlinear_jac(w);
  gsl_matrix* cov = gsl_matrix_alloc(2, 2);
  gsl_multifit_nlinear_covar(J, 0.0, cov);
  double chi2 = 0.0;
  gsl_blas_ddot(gsl_multifit_nlinear_residual(w), gsl_multifit_nlinear_residual(w), &chi2);
  const double s2 = chi2 / static_cast<double>(mu.size() - 2);
  TransitionFit f;
  f.n = mu.size();
  f.a = gsl_vector_get(gsl_multifit_nlinear_position(w), 0);
  f.mu_c = gsl_vector_get(gsl_multifit_nlinear_position(w), 1);
  f.a_error = std::sqrt(gsl_matrix_get(cov, 0, 0) * s2);
  f.mu_c_error = std::sqrt(gsl_matrix_get(cov, 1, 1) * s2);
  f.cov = gsl_matrix_get(cov, 0, 1) * s2;
  f.chi2 = chi2;
  f.iterations = static_cast<int>(gsl_multifit_nlinear_niter(w));
  gsl_matrix_free(cov);
  gsl_multifit_nlinear_free(w);
  if (status != GSL_SUCCESS || !std::isfinite(f.a) || !std::isfinite(f.mu_c))
    throw InputError("transition fit: t_c = a/(mu - mu_c)^2 did not converge (" + std::string(gsl_strerror(status)) + ")");
  return f;
}

InverseFit fit_inverse(std::span<const double> x, std::span<const double> y) {
  check_sizes(x, y, 2, "1/x fit");
  std::vector<double> inv;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(x[i] != 0.0) || !std::isfinite(x[i])) {
      std::ostringstream s;
      s << "1/x fit: x[" << i << "] = " << x[i] << ": must be finite and non-zero";
      throw InputError(s.str());
    }
    inv.push_back(1.0 / x[i]);
  }
  const GslQuiet quiet;
  double c1, cov11, sumsq;
  gsl_fit_mul(inv.data(), 1, y.data(), 1, inv.size(), &c1, &cov11, &sumsq);
  InverseFit f;
  f.n = inv.size();
  f.a = c1;
  f.a_error = std::sqrt(cov11);  // already scaled by the residual scatter
  f.chi2 = sumsq;
  return f;
}

double volume_fraction(double v_free, double r_inner, double r_outer, double y_top, double y_b) {
  const double h = y_top - y_b;
  if (!(h > 0.0)) {
    std::ostringstream s;
    s << "volume fraction: y_top - y_b = " << h << ": the cell height must be > 0";
    throw InputError(s.str());
  }
  return v_free / (units::pi * (r_outer * r_outer - r_inner * r_inner) * h);
}

}  // namespace shearcell::analysis
