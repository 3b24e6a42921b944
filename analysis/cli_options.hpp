#pragma once
// Command-line options of shearcell-analyze: the values of one subcommand's command line, parsed
// by the programs' common layer over Boost.Program_options (cli/cli.hpp: syntax, --help,
// unknown and repeated options), read as numbers, lists and times.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "cli/cli.hpp"

namespace shearcell::analysis {

class CliOptions {
 public:
  CliOptions(const cli::Command& command, const std::vector<std::string>& args) : parsed_(command.parse(args)) {}

  const std::vector<std::string>& positional() const { return parsed_.positional(); }
  bool has(const std::string& name) const { return parsed_.has(name); }
  bool flag(const std::string& name) const { return has(name); }
  std::string get(const std::string& name, const std::string& fallback) const;
  std::optional<std::string> get(const std::string& name) const { return parsed_.get(name); }
  // Numbers: InputError naming the option and the text when it does not parse.
  double number(const std::string& name, double fallback) const;
  std::optional<double> number(const std::string& name) const;
  int integer(const std::string& name, int fallback) const;
  // "A-B" ranges and comma lists of integers, e.g. "2-252" or "2,4,8,16".
  std::vector<int> integer_list(const std::string& name, const std::string& fallback) const;
  // Times (cli::parse_time): plain seconds, "5s" or a multiple of t_w, "0.1Tw".
  std::optional<double> time(const std::string& name, double t_w) const;
  double time(const std::string& name, double fallback, double t_w) const;
  // Comma list of times, e.g. "0.01Tw,0.1Tw,0.5".
  std::vector<double> time_list(const std::string& name, const std::string& fallback, double t_w) const;
  // Every option given, for the result file's /parameters.
  std::map<std::string, std::string> all() const { return parsed_.all(); }

 private:
  cli::Parsed parsed_;
};

}  // namespace shearcell::analysis
