#include "analysis/cli_options.hpp"

#include <charconv>
#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "core/text.hpp"

namespace shearcell::analysis {

namespace {

std::string join(const std::set<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "--" : ", --") + n;
  return s;
}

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

CliOptions::CliOptions(const std::string& subcommand, const std::vector<std::string>& args,
                       const std::set<std::string>& valued, const std::set<std::string>& flags)
    : subcommand_(subcommand) {
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a.size() < 3 || a.compare(0, 2, "--") != 0) {
      positional_.push_back(a);
      continue;
    }
    std::string name = a.substr(2), value;
    const auto eq = name.find('=');
    const bool inline_value = eq != std::string::npos;
    if (inline_value) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    if (flags.count(name)) {
      if (inline_value) throw InputError(subcommand + ": option --" + shown(name) + " takes no value");
      values_[name] = "";
    } else if (valued.count(name)) {
      if (!inline_value) {
        // "--wall --out x": the next word is an option, not the missing value.
        if (i + 1 >= args.size() || args[i + 1].compare(0, 2, "--") == 0)
          throw InputError(subcommand + ": option --" + shown(name) + " needs a value");
        value = args[++i];
      }
      values_[name] = value;
    } else {
      std::set<std::string> all = valued;
      all.insert(flags.begin(), flags.end());
      throw InputError(subcommand + ": unknown option --" + shown(name) + " (valid: " + join(all) + ")");
    }
  }
}

std::optional<std::string> CliOptions::get(const std::string& name) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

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

std::vector<double> CliOptions::time_list(const std::string& name, const std::string& fallback, double t_w) const {
  const std::string text = get(name, fallback);
  std::vector<double> out;
  for (const std::string& item : split(text, ',')) {
    const bool in_tw = item.size() >= 2 && item.compare(item.size() - 2, 2, "Tw") == 0;
    if (!in_tw) {
      out.push_back(to_double(name, item));
      continue;
    }
    if (!(t_w > 0.0))
      throw InputError("--" + name + " = " + shown_quoted(text) + ": Tw is not defined for this run (wall_period = 0)");
    const std::string number = item.substr(0, item.size() - 2);
    out.push_back((number.empty() ? 1.0 : to_double(name, number)) * t_w);
  }
  if (out.empty()) throw InputError("--" + name + " = " + shown_quoted(text) + ": empty list");
  return out;
}

}  // namespace shearcell::analysis
