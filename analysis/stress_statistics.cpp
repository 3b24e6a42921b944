#include "analysis/stress_statistics.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace shearcell::analysis {

namespace {
double scale_of(const StressSeries& s, Component c) {
  const double mean = c == Component::normal ? s.mean_sigma_n() : s.mean_sigma_t();
  return mean;
}
}  // namespace

std::vector<double> scaled_values(const StressSeries& s, Component c) {
  const double mean = scale_of(s, c);
  std::vector<double> out(s.jn.size(), 0.0);
  const auto& j = c == Component::normal ? s.jn : s.jt;
  for (int k = 0; k < s.n_sensors; ++k) {
    const double f = 1.0 / (s.area[k] * s.dt * mean);
    for (std::int64_t w = 0; w < s.n_windows; ++w)
      out[static_cast<std::size_t>(k) * static_cast<std::size_t>(s.n_windows) + w] = j[s.at(k, w)] * f;
  }
  return out;
}

std::vector<double> nonzero_scaled_values(const StressSeries& s, Component c) {
  const double mean = scale_of(s, c);
  std::vector<double> out;
  const auto& j = c == Component::normal ? s.jn : s.jt;
  for (int k = 0; k < s.n_sensors; ++k) {
    const double f = 1.0 / (s.area[k] * s.dt * mean);
    for (std::int64_t w = 0; w < s.n_windows; ++w)
      if (s.count[s.at(k, w)] > 0) out.push_back(j[s.at(k, w)] * f);
  }
  return out;
}

double width_of(std::span<const double> values, std::uint64_t zeros) {
  const double n = static_cast<double>(values.size() + zeros);
  if (n == 0.0) return std::nan("");
  double sum = 0.0;
  for (double v : values) sum += v;
  const double mean = sum / n;
  double ss = static_cast<double>(zeros) * mean * mean;
  for (double v : values) ss += (v - mean) * (v - mean);
  return std::sqrt(ss / n) / mean;
}

StressStatistics compute_statistics(const StressSeries& s) {
  StressStatistics st;
  st.mean_sigma_n = s.mean_sigma_n();
  st.mean_sigma_t = s.mean_sigma_t();
  st.n_values = s.count.size();
  std::uint64_t contacts = 0;
  for (auto c : s.count) {
    contacts += c;
    st.n_nonzero += c > 0;
  }
  st.zero_fraction = st.n_values ? 1.0 - static_cast<double>(st.n_nonzero) / static_cast<double>(st.n_values) : 0.0;
  st.mean_contacts = st.n_values ? static_cast<double>(contacts) / static_cast<double>(st.n_values) : 0.0;
  for (Component c : {Component::normal, Component::tangential}) {
    const std::vector<double> nz = nonzero_scaled_values(s, c);
    double sum = 0.0;
    for (double v : nz) sum += v;
    const double mean_nz = nz.empty() ? std::nan("") : sum / static_cast<double>(nz.size());
    const double width = width_of(nz, st.n_values - st.n_nonzero);
    (c == Component::normal ? st.mean_nz_n : st.mean_nz_t) = mean_nz;
    (c == Component::normal ? st.width_n : st.width_t) = width;
  }
  return st;
}

Histogram make_histogram(std::span<const double> values, int bins, double lo, double hi) {
  if (bins < 1) throw InputError("--bins = " + std::to_string(bins) + ": must be >= 1");
  if (lo == hi) {
    if (values.empty()) {
      lo = 0.0;
      hi = 1.0;
    } else {
      const auto [mn, mx] = std::minmax_element(values.begin(), values.end());
      lo = *mn >= 0.0 ? 0.0 : *mn;
      hi = *mx > lo ? *mx : lo + 1.0;
    }
  }
  Histogram h;
  h.edges.resize(bins + 1);
  for (int b = 0; b <= bins; ++b) h.edges[b] = lo + (hi - lo) * b / bins;
  h.edges[bins] = hi;
  h.counts.assign(bins, 0.0);
  const double scale = bins / (hi - lo);
  for (double v : values) {
    if (!(v >= lo && v <= hi)) {
      ++h.outside;
      continue;
    }
    int b = std::min(static_cast<int>((v - lo) * scale), bins - 1);
    if (v < h.edges[b]) --b;
    else if (b + 1 < bins && v >= h.edges[b + 1]) ++b;
    h.counts[b] += 1.0;
    ++h.total;
  }
  h.density.resize(bins);
  for (int b = 0; b < bins; ++b)
    h.density[b] = h.total ? h.counts[b] / (static_cast<double>(h.total) * (h.edges[b + 1] - h.edges[b])) : 0.0;
  return h;
}

}  // namespace shearcell::analysis
