#include "cli/cli.hpp"

#include <boost/program_options.hpp>
#include <charconv>
#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "core/text.hpp"

namespace po = boost::program_options;

namespace shearcell::cli {

std::optional<std::string> Parsed::get(const std::string& name) const {
  const auto it = values_.find(name);
  if (it == values_.end() || it->second.empty()) return std::nullopt;
  return it->second.back();
}

std::vector<std::string> Parsed::all_of(const std::string& name) const {
  const auto it = values_.find(name);
  return it == values_.end() ? std::vector<std::string>{} : it->second;
}

std::map<std::string, std::string> Parsed::all() const {
  std::map<std::string, std::string> m;
  for (const auto& [k, v] : values_) {
    std::string s;
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? "\n" : "") + v[i];
    m[k] = s;
  }
  return m;
}

Command::Command(std::string name, std::string usage, std::string about, std::vector<Option> options, int positional,
                 std::string positional_name)
    : name_(std::move(name)),
      usage_(std::move(usage)),
      about_(std::move(about)),
      positional_name_(std::move(positional_name)),
      options_(std::move(options)),
      positional_(positional) {
  options_.push_back({"help", "", "print this help and exit"});
}

namespace {

po::options_description describe(const std::vector<Option>& options) {
  po::options_description desc("options", 100, 40);
  for (const Option& o : options) {
    if (o.value.empty())
      desc.add_options()(o.name.c_str(), po::bool_switch(), o.help.c_str());
    else if (o.repeats)
      desc.add_options()(o.name.c_str(), po::value<std::vector<std::string>>()->composing()->value_name(o.value),
                         o.help.c_str());
    else
      desc.add_options()(o.name.c_str(), po::value<std::string>()->value_name(o.value), o.help.c_str());
  }
  return desc;
}

}  // namespace

bool Command::wants_help(const std::vector<std::string>& args) {
  for (const auto& a : args)
    if (a == "--help" || a == "-h") return true;
  return false;
}

// Words filled into lines of at most `width` characters, each paragraph ('\n') on its own.
static std::string wrapped(const std::string& text, std::size_t width) {
  std::string out, para;
  std::istringstream paras(text);
  while (std::getline(paras, para)) {
    std::istringstream words(para);
    std::string word, line;
    while (words >> word) {
      if (!line.empty() && line.size() + 1 + word.size() > width) {
        out += line + "\n";
        line.clear();
      }
      line += (line.empty() ? "" : " ") + word;
    }
    out += line + "\n";
  }
  return out;
}

std::string Command::help() const {
  std::ostringstream os;
  os << "usage:\n" << usage_ << "\n";
  if (!about_.empty()) os << "\n" << wrapped(about_, 98);
  os << "\n" << describe(options_);
  return os.str();
}

Parsed Command::parse(const std::vector<std::string>& args) const {
  const po::options_description desc = describe(options_);
  po::parsed_options parsed(&desc);
  Parsed p;
  const auto valid = [&] {
    std::string s;
    for (const Option& o : options_) s += (s.empty() ? "--" : ", --") + o.name;
    return s;
  };
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a.size() < 3 || a.compare(0, 2, "--") != 0) {
      if (positional_ >= 0 && static_cast<int>(p.positional_.size()) >= positional_)
        throw InputError(name_ + (positional_ == 0 ? ": takes no arguments, not " + shown_quoted(a)
                                                   : ": too many arguments (" + shown_quoted(a) + " after " +
                                                         positional_name_ + ")"));
      p.positional_.push_back(a);
      continue;
    }
    std::string name = a.substr(2), value;
    const auto eq = name.find('=');
    const bool inline_value = eq != std::string::npos;
    if (inline_value) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    const Option* o = nullptr;
    for (const Option& x : options_)
      if (x.name == name) o = &x;
    if (!o) throw InputError(name_ + ": unknown option --" + shown(name) + " (valid: " + valid() + ")");
    const bool flag = o->value.empty();
    if (flag && inline_value) throw InputError(name_ + ": option --" + name + " takes no value");
    if (!flag && !inline_value) {
      // "--wall --out x": the next word is an option, not the missing value.
      if (i + 1 >= args.size() || args[i + 1].compare(0, 2, "--") == 0)
        throw InputError(name_ + ": option --" + name + " needs a value");
      value = args[++i];
    }
    if (!o->repeats && p.values_.count(name))
      throw InputError(name_ + ": option --" + name + " given twice" + (flag ? "" : " (it takes one value)"));
    p.values_[name].push_back(value);
    parsed.options.emplace_back(name, flag ? std::vector<std::string>{} : std::vector<std::string>{value});
  }
  po::variables_map vm;  // Boost's own checks of the values against their declarations
  try {
    po::store(parsed, vm);
    po::notify(vm);
  } catch (const po::error& e) {
    throw InputError(name_ + ": " + e.what());
  }
  return p;
}

namespace {

bool to_number(std::string_view v, double& out) {
  if (v.size() > 1 && v[0] == '+' && v[1] != '-' && v[1] != '+') v.remove_prefix(1);
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), out);
  return !v.empty() && ec == std::errc{} && end == v.data() + v.size() && std::isfinite(out);
}

}  // namespace

double parse_time(const std::string& option, const std::string& text, double t_w) {
  std::string_view v = text;
  const auto fail = [&](const std::string& why) -> double {
    throw InputError("--" + option + " = " + shown_quoted(text) + ": " + why);
  };
  const bool in_tw = v.size() >= 2 && v.substr(v.size() - 2) == "Tw";
  const bool in_s = !in_tw && v.size() >= 2 && v.back() == 's';
  if (in_tw || in_s) v.remove_suffix(in_tw ? 2 : 1);
  double x = 1.0;
  if (!(in_tw && v.empty()) && !to_number(v, x))
    return fail("not a time (plain seconds, e.g. 0.5, or 0.5s, or a multiple of T_w, e.g. 0.1Tw)");
  if (!in_tw) return x;
  if (!(t_w > 0.0) || !std::isfinite(t_w))
    return fail("Tw is not defined for this run (wall_period = 0); give the time in s");
  const double t = x * t_w;
  if (!std::isfinite(t)) return fail("not a finite time");
  return t;
}

std::vector<double> parse_time_list(const std::string& option, const std::string& text, double t_w) {
  std::vector<double> out;
  std::string item;
  std::istringstream in(text);
  while (std::getline(in, item, ',')) out.push_back(parse_time(option, item, t_w));
  if (out.empty() || (!text.empty() && text.back() == ','))
    throw InputError("--" + option + " = " + shown_quoted(text) + ": empty list");
  return out;
}

}  // namespace shearcell::cli
