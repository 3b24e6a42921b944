#pragma once
// n-fits of the non-zero stress PDF (the paper's eq. fdist, docs/analysis.md):
//   P_nz(s) = c s^n exp(-s / sigma0),  sigma0 = <s>_nz / (n + 1),  c = 1 / (Gamma(n+1) sigma0^(n+1)),
// a Gamma distribution of shape k = n + 1 whose mean is pinned to the measured <s>_nz; n (> -1)
// is the only free parameter. The predicted width (eq. a_width2) is sqrt(sigma0 + <s>_nz - 1).
//
// fit_n_mle: maximum likelihood over the non-zero values (GSL Brent minimiser on -log L, using
//   gsl_sf_lngamma). With the mean pinned, log L(n)/N = -lnGamma(k) - k ln(m/k) + (k-1) <ln s> - k;
//   this is the profile likelihood of the two-parameter Gamma, so its curvature gives the error:
//   n_error = 1 / sqrt(N (psi'(k) - 1/k)) (observed Fisher information).
// fit_n_lsq: least squares on the histogram (as the paper), residual = density - model bin
//   average, the model integrated over each bin with the regularised incomplete Gamma function
//   (no bin-centre bias). n_error = sqrt(s^2 / sum_b (d model_b / dn)^2), s^2 = SSR / (bins - 1),
//   the Gauss-Newton curvature of the residual sum of squares.
// Only values > 0 enter either fit (ln 0 is undefined).
#include <cstdint>
#include <span>
#include <string>

#include "analysis/stress_statistics.hpp"

namespace shearcell::analysis {

struct NFit {
  std::string method;       // "mle" or "lsq"
  double n = 0.0;
  double n_error = 0.0;
  double sigma0 = 0.0;
  double c = 0.0;
  double mean_nz = 0.0;     // <s>_nz used to pin the mean
  double predicted_width = 0.0;
  double objective = 0.0;   // -log L / N (mle) or SSR (lsq) at the optimum
  std::uint64_t n_samples = 0;
};

// P_nz(s) of the fitted form.
double nfit_density(double s, double n, double mean_nz);

NFit fit_n_mle(std::span<const double> nonzero_values);
// mean_nz: <s>_nz of the values the histogram was made from; n_samples: how many.
NFit fit_n_lsq(const Histogram& h, double mean_nz, std::uint64_t n_samples);

}  // namespace shearcell::analysis
