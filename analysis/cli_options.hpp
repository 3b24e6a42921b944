#pragma once
// Command-line options of shearcell-analyze: `--name value` or `--name=value`, flags without a
// value, everything else positional. Unknown options are InputErrors listing the valid ones.
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace shearcell::analysis {

class CliOptions {
 public:
  // `valued`: options that take a value; `flags`: options that do not.
  CliOptions(const std::string& subcommand, const std::vector<std::string>& args, const std::set<std::string>& valued,
             const std::set<std::string>& flags = {});

  const std::vector<std::string>& positional() const { return positional_; }
  bool has(const std::string& name) const { return values_.count(name) > 0; }
  bool flag(const std::string& name) const { return has(name); }
  std::string get(const std::string& name, const std::string& fallback) const;
  std::optional<std::string> get(const std::string& name) const;
  // Numbers: InputError naming the option and the text when it does not parse.
  double number(const std::string& name, double fallback) const;
  std::optional<double> number(const std::string& name) const;
  int integer(const std::string& name, int fallback) const;
  // "A-B" ranges and comma lists of integers, e.g. "2-252" or "2,4,8,16".
  std::vector<int> integer_list(const std::string& name, const std::string& fallback) const;
  // Comma list of times; a value may end in "Tw" (a multiple of t_w), e.g. "0.01Tw,0.1Tw,0.5".
  std::vector<double> time_list(const std::string& name, const std::string& fallback, double t_w) const;
  // Every option given, for the result file's /parameters.
  const std::map<std::string, std::string>& all() const { return values_; }

 private:
  std::string subcommand_;
  std::vector<std::string> positional_;
  std::map<std::string, std::string> values_;
};

}  // namespace shearcell::analysis
