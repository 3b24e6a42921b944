#pragma once
// Fits across runs (docs/analysis.md). Every error is a standard error from the fit's covariance scaled by
// the residual variance chi^2 / (n - p) (the data carry no error bars of their own).
//   fit_power_law   y = a x^b: ordinary least squares of ln y on ln x (gsl_fit_linear);
//                   a_error = a * se(ln a). Bagnold: <sigma> = a V^b.
//   fit_transition  t_c = a / (mu - mu_c)^2, mu > mu_c: nonlinear least squares (GSL
//                   multifit_nlinear, trust region, Levenberg-Marquardt) on ln t_c, i.e. with
//                   relative errors (t_c spans decades near mu_c, and its scatter grows with
//                   it), started from the linear fit of 1/sqrt(t_c) = (mu - mu_c) / sqrt(a).
//   fit_inverse     y = a / x through the origin in 1/x (gsl_fit_mul). t_e = a / V.
//   volume_fraction nu = V_free / (pi (R_o^2 - R_i^2) (y_top - y_b)), the settled wall position.
#include <cstddef>
#include <span>

namespace shearcell::analysis {

struct PowerLawFit {
  double a = 0.0, a_error = 0.0;
  double b = 0.0, b_error = 0.0;
  double cov_lna_b = 0.0;
  double chi2 = 0.0;  // of ln y
  std::size_t n = 0;
};

struct TransitionFit {
  double a = 0.0, a_error = 0.0;
  double mu_c = 0.0, mu_c_error = 0.0;
  double cov = 0.0;   // cov(a, mu_c)
  double chi2 = 0.0;  // of ln t_c
  std::size_t n = 0;
  int iterations = 0;
};

struct InverseFit {
  double a = 0.0, a_error = 0.0;
  double chi2 = 0.0;
  std::size_t n = 0;
};

PowerLawFit fit_power_law(std::span<const double> x, std::span<const double> y);
TransitionFit fit_transition(std::span<const double> mu, std::span<const double> t_c);
InverseFit fit_inverse(std::span<const double> x, std::span<const double> y);
double volume_fraction(double v_free, double r_inner, double r_outer, double y_top, double y_b);

}  // namespace shearcell::analysis
