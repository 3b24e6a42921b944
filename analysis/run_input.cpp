#include "analysis/run_input.hpp"

#include <filesystem>
#include <sstream>

#include "analysis/format.hpp"
#include "core/text.hpp"

namespace shearcell::analysis {

namespace {
std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}
}  // namespace

RunInput::RunInput(const std::string& path) : path_(path) {
  if (!std::filesystem::exists(path)) throw InputError(shown(path) + ": no such run file");
  try {
    reader_ = std::make_unique<RunFileReader>(path);
    header_ = reader_->header();
    lengths_ = reader_->lengths();
  } catch (const FileError& e) {
    throw InputError(e.what());
  }
  if (header_.geometry != "couette")
    throw InputError(shown(path) + ": geometry is " + shown_quoted(header_.geometry) +
                     "; wall stresses need a couette run");
}

CellGeometry RunInput::cell() const {
  return CellGeometry{header_.r_inner, header_.r_outer, header_.y_top, header_.top_omega, header_.bottom_omega};
}

void RunInput::check_range(double t_from, double t_to) const {
  // Allow a relative 1e-12 slack: t_end may be written as a sum of steps.
  const double slack = 1e-12 * std::max(1.0, std::abs(header_.t_end));
  if (t_from < header_.t_start - slack)
    throw InputError("--from = " + fmt(t_from) + " s: before the start of the run " + shown(path_) +
                     " (t_start = " + fmt(header_.t_start) + " s)");
  if (t_to > header_.t_end + slack)
    throw InputError("--to = " + fmt(t_to) + " s: beyond the end of the run " + shown(path_) +
                     " (t_end = " + fmt(header_.t_end) + " s)");
  if (!(t_to > t_from))
    throw InputError("time range [" + fmt(t_from) + ", " + fmt(t_to) + ") s is empty (run " + shown(path_) +
                     " spans [" + fmt(header_.t_start) + ", " + fmt(header_.t_end) + "] s)");
}

std::string RunInput::config_value(const std::string& dotted_key) const {
  const auto dot = dotted_key.find('.');
  const std::string section = dot == std::string::npos ? "" : dotted_key.substr(0, dot);
  const std::string key = dot == std::string::npos ? dotted_key : dotted_key.substr(dot + 1);
  std::istringstream in(header_.config);
  std::string line, current;
  while (std::getline(in, line)) {
    const auto hash = line.find_first_of("#;");
    if (hash != std::string::npos) line = line.substr(0, hash);
    line = trim(line);
    if (line.empty()) continue;
    if (line.front() == '[' && line.back() == ']') {
      current = trim(line.substr(1, line.size() - 2));
      continue;
    }
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    if (current == section && trim(line.substr(0, eq)) == key) return trim(line.substr(eq + 1));
  }
  return "";
}

}  // namespace shearcell::analysis
