#include "analysis/result_units.hpp"

#include <span>
#include <string_view>
#include <utility>

namespace shearcell::analysis {

namespace {

constexpr const char* kStress = "rho_s <d>^2/s^2";
using Entry = std::pair<std::string_view, std::string_view>;

// Attributes: the root's, /provenance's, /parameters' and the results'.
constexpr Entry attribute_table[] = {
    {"format", "text"}, {"result_format_version", "1"}, {"program_version", "text"}, {"subcommand", "text"},
    {"command_line", "text"}, {"failed", "text"}, {"input_files", "text"}, {"input_program_versions", "text"},
    // /parameters
    {"wall", "text"}, {"glued", "text"}, {"sensors", "text"}, {"t_from", "s"}, {"t_to", "s"}, {"dt", "s"},
    {"dt_rule", "text"}, {"bins", "count"}, {"n_windows", "count"}, {"dts", "s"}, {"sectors", "count"},
    {"steady_fraction", "1"}, {"smooth", "count"}, {"source", "text"}, {"binning", "text"}, {"window", "s"},
    {"ybins", "count"}, {"rbins", "count"}, {"kind", "text"}, {"x", "text"},
    // /sensors, /pdf/*, /stress, /summary, /nfit/*, /corr, /energy, /widths, /fit
    {"layout", "text"}, {"bounds", "text"}, {"total", "count"}, {"outside", "count"},
    {"mean_sigma_n", kStress}, {"mean_sigma_t", kStress}, {"mean_nz", "1"}, {"width", "1"},
    {"mean_nz_t", "1"}, {"width_t", "1"}, {"zero_fraction", "1"}, {"mean_contacts", "count"},
    {"n_values", "count"}, {"n_nonzero", "count"}, {"component", "text"}, {"n", "1"}, {"n_error", "1"},
    {"sigma0", "1"}, {"c", "1"}, {"predicted_width", "1"}, {"objective", "1"}, {"n_samples", "count"},
    {"decay_time", "s"}, {"definition", "text"}, {"rows", "text"}, {"steady", "1"}, {"steady_error", "1"},
    {"steady_from", "s"}, {"t_c", "s"}, {"t_e", "s"}, {"t_c_none", "text"}, {"t_e_none", "text"},
    {"tangent_zero", "s"}, {"tangent_steady", "s"}, {"t_max_slope", "s"}, {"e_max_slope", "1"},
    {"max_slope", "1/s"}, {"tangent", "text"}, {"excluded", "text"}, {"y", "text"},
};

// Datasets.
constexpr Entry dataset_table[] = {
    {"input_log_length", "count"}, {"input_t_start", "s"}, {"input_t_end", "s"}, {"area", "<d>^2"},
    {"edges", "1"}, {"counts", "count"}, {"density", "1"}, {"sigma_n", kStress}, {"sigma_t", kStress},
    {"count", "count"}, {"t", "s"}, {"model_x", "1"}, {"model_density", "1"}, {"lag", "s"}, {"nn", "1"},
    {"nt", "1"}, {"pairs", "count"}, {"scaled_energy", "1"}, {"smoothed", "1"}, {"tangent", "1"},
    // /widths, /collapse
    {"dt", "s"}, {"m", "count"}, {"n_windows", "count"}, {"aggregated", "1"}, {"width", "1"}, {"mean_nz", "1"},
    {"width_t", "1"}, {"mean_nz_t", "1"}, {"zero_fraction", "1"}, {"mean_contacts", "count"}, {"slope", "1"},
    {"dt_area", "s <d>^2"}, {"mean_sigma_n", kStress}, {"mean_sigma_t", kStress},
    {"bin_x", "s <d>^2"}, {"bin_width", "1"}, {"bin_slope", "1"},
    // /profiles: y_edges, r_edges and the bins' quantities (prefix y_, r_ or yr_ stripped)
    {"y_edges", "<d>"}, {"r_edges", "<d>"}, {"t_from", "s"}, {"t_to", "s"}, {"n_samples", "count"},
    {"nu", "1"}, {"vtheta", "<d>/s"}, {"vtheta_scaled", "1"}, {"d", "<d>"}, {"weight", "<d>^3"},
};

std::optional<std::string> find(std::span<const Entry> table, std::string_view name) {
  for (const auto& [n, u] : table)
    if (n == name) return std::string(u);
  return std::nullopt;
}

}  // namespace

std::optional<std::string> result_units(const std::string& path, const std::string& name, bool attribute) {
  // `x` means dt A_s only in widths' /collapse; elsewhere (a fit's) its writer gives its units.
  if (!attribute && name == "x") return path == "/collapse" ? std::optional<std::string>("s <d>^2") : std::nullopt;
  if (attribute) {
    // /parameters holds every option as given ("--dt" = "0.1Tw"): text.
    if (name.starts_with("--")) return "text";
    return find(attribute_table, name);
  }
  if (auto u = find(dataset_table, name)) return u;
  for (std::string_view prefix : {"yr_", "y_", "r_"})
    if (name.starts_with(prefix)) return find(dataset_table, std::string_view(name).substr(prefix.size()));
  return std::nullopt;
}

}  // namespace shearcell::analysis
