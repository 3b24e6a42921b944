#include "analysis/cli_options.hpp"

#include <charconv>
#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "core/text.hpp"

namespace shearcell::analysis {

namespace {

double to_double(const std::string& option, const std::string& text) {
  double v = 0.0;
  const auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || p != text.data() + text.size() || !std::isfinite(v))
    throw InputError("--" + option + " = " + shown_quoted(text) + ": not a number");
  return v;
}

int to_int(const std::string& option, const std::string& text) {
  int v = 0;
  const auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || p != text.data() + text.size())
    throw InputError("--" + option + " = " + shown_quoted(text) + ": not an integer");
  return v;
}

std::vector<std::string> split(const std::string& s, char c) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream in(s);
  while (std::getline(in, cur, c)) out.push_back(cur);
  return out;
}

}  // namespace

std::string CliOptions::get(const std::string& name, const std::string& fallback) const {
  return get(name).value_or(fallback);
}

std::optional<double> CliOptions::number(const std::string& name) const {
  const auto v = get(name);
  if (!v) return std::nullopt;
  return to_double(name, *v);
}

double CliOptions::number(const std::string& name, double fallback) const { return number(name).value_or(fallback); }

int CliOptions::integer(const std::string& name, int fallback) const {
  const auto v = get(name);
  return v ? to_int(name, *v) : fallback;
}

std::vector<int> CliOptions::integer_list(const std::string& name, const std::string& fallback) const {
  const std::string text = get(name, fallback);
  std::vector<int> out;
  for (const std::string& item : split(text, ',')) {
    const auto dash = item.find('-', 1);
    if (dash == std::string::npos) {
      out.push_back(to_int(name, item));
      continue;
    }
    const int a = to_int(name, item.substr(0, dash)), b = to_int(name, item.substr(dash + 1));
    if (b < a || b - a > 1000000)
      throw InputError("--" + name + " = " + shown_quoted(text) + ": range " + shown(item) + " is empty or too long");
    for (int m = a; m <= b; ++m) out.push_back(m);
  }
  if (out.empty()) throw InputError("--" + name + " = " + shown_quoted(text) + ": empty list");
  return out;
}

std::optional<double> CliOptions::time(const std::string& name, double t_w) const {
  const auto v = get(name);
  if (!v) return std::nullopt;
  return cli::parse_time(name, *v, t_w);
}

double CliOptions::time(const std::string& name, double fallback, double t_w) const {
  return time(name, t_w).value_or(fallback);
}

std::vector<double> CliOptions::time_list(const std::string& name, const std::string& fallback, double t_w) const {
  return cli::parse_time_list(name, get(name, fallback), t_w);
}

}  // namespace shearcell::analysis
