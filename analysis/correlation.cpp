#include "analysis/correlation.hpp"

#include <fftw3.h>

#include <complex>
#include <memory>

#include "analysis/stress_statistics.hpp"
#include "core/error.hpp"

namespace shearcell::analysis {

namespace {

// Smallest 2^a 3^b 5^c >= n: sizes FFTW transforms fast.
std::int64_t fast_size(std::int64_t n) {
  for (std::int64_t m = std::max<std::int64_t>(n, 1);; ++m) {
    std::int64_t r = m;
    for (int p : {2, 3, 5})
      while (r % p == 0) r /= p;
    if (r == 1) return m;
  }
}

struct FftwFree {
  void operator()(void* p) const { fftw_free(p); }
};
template <class T>
using FftwBuffer = std::unique_ptr<T[], FftwFree>;
template <class T>
FftwBuffer<T> fftw_buffer(std::int64_t n) {
  return FftwBuffer<T>(static_cast<T*>(fftw_malloc(sizeof(T) * static_cast<std::size_t>(n))));
}

void check(std::span<const double> a, std::span<const double> b, int n_sensors, std::int64_t n,
           std::int64_t max_lag) {
  if (n_sensors < 1 || n < 1) throw InputError("correlation: no sensor or no window");
  if (a.size() != static_cast<std::size_t>(n_sensors) * n || b.size() != a.size())
    throw InputError("correlation: series sizes do not match n_sensors x n_windows");
  if (max_lag < 0 || max_lag >= n)
    throw InputError("correlation: max lag " + std::to_string(max_lag) + " windows: must be in [0, " +
                     std::to_string(n - 1) + "]");
}

}  // namespace

std::vector<double> cross_correlation(std::span<const double> a, std::span<const double> b, int n_sensors,
                                      std::int64_t n, std::int64_t max_lag) {
  check(a, b, n_sensors, n, max_lag);
  const std::int64_t L = fast_size(n + max_lag);
  const std::int64_t nc = L / 2 + 1;
  auto in = fftw_buffer<double>(L);
  auto fa = fftw_buffer<fftw_complex>(nc);
  auto fb = fftw_buffer<fftw_complex>(nc);
  auto acc = fftw_buffer<fftw_complex>(nc);
  fftw_plan pa = fftw_plan_dft_r2c_1d(static_cast<int>(L), in.get(), fa.get(), FFTW_ESTIMATE);
  fftw_plan pb = fftw_plan_dft_r2c_1d(static_cast<int>(L), in.get(), fb.get(), FFTW_ESTIMATE);
  fftw_plan back = fftw_plan_dft_c2r_1d(static_cast<int>(L), acc.get(), in.get(), FFTW_ESTIMATE);
  for (std::int64_t k = 0; k < nc; ++k) acc[k][0] = acc[k][1] = 0.0;
  for (int s = 0; s < n_sensors; ++s) {
    const double* as = a.data() + static_cast<std::size_t>(s) * n;
    const double* bs = b.data() + static_cast<std::size_t>(s) * n;
    for (std::int64_t i = 0; i < L; ++i) in[i] = i < n ? as[i] : 0.0;
    fftw_execute(pa);
    for (std::int64_t i = 0; i < L; ++i) in[i] = i < n ? bs[i] : 0.0;
    fftw_execute(pb);
    // conj(A) B is the transform of sum_w a(w) b(w + tau).
    for (std::int64_t k = 0; k < nc; ++k) {
      acc[k][0] += fa[k][0] * fb[k][0] + fa[k][1] * fb[k][1];
      acc[k][1] += fa[k][0] * fb[k][1] - fa[k][1] * fb[k][0];
    }
  }
  fftw_execute(back);
  std::vector<double> c(static_cast<std::size_t>(max_lag + 1));
  for (std::int64_t tau = 0; tau <= max_lag; ++tau)
    c[tau] = in[tau] / static_cast<double>(L) / (static_cast<double>(n_sensors) * static_cast<double>(n - tau));
  fftw_destroy_plan(pa);
  fftw_destroy_plan(pb);
  fftw_destroy_plan(back);
  return c;
}

std::vector<double> reference_cross_correlation(std::span<const double> a, std::span<const double> b,
                                                int n_sensors, std::int64_t n, std::int64_t max_lag) {
  check(a, b, n_sensors, n, max_lag);
  std::vector<double> c(static_cast<std::size_t>(max_lag + 1), 0.0);
  for (std::int64_t tau = 0; tau <= max_lag; ++tau) {
    double sum = 0.0;
    for (int s = 0; s < n_sensors; ++s)
      for (std::int64_t w = 0; w + tau < n; ++w)
        sum += a[static_cast<std::size_t>(s) * n + w] * b[static_cast<std::size_t>(s) * n + w + tau];
    c[tau] = sum / (static_cast<double>(n_sensors) * static_cast<double>(n - tau));
  }
  return c;
}

Correlation stress_correlations(const StressSeries& s, std::int64_t max_lag) {
  if (max_lag < 0) max_lag = s.n_windows / 2;
  const std::vector<double> a = scaled_values(s, Component::normal);
  const std::vector<double> b = scaled_values(s, Component::tangential);
  Correlation c;
  c.nn = cross_correlation(a, a, s.n_sensors, s.n_windows, max_lag);
  c.nt = cross_correlation(a, b, s.n_sensors, s.n_windows, max_lag);
  for (std::int64_t tau = 0; tau <= max_lag; ++tau) {
    c.lag.push_back(static_cast<double>(tau) * s.dt);
    c.pairs.push_back(static_cast<std::uint64_t>(s.n_sensors) * static_cast<std::uint64_t>(s.n_windows - tau));
  }
  return c;
}

}  // namespace shearcell::analysis
