#pragma once
// The command line of both programs (shearcell, shearcell-analyze): one thin layer over
// Boost.Program_options, so that every command and subcommand has the same syntax, the same
// `--help` (each option with its unit and default) and the same one-line errors (InputError,
// exit status 2):
//   COMMAND: unknown option --X (valid: --a, --b, ...)
//   COMMAND: option --X needs a value          COMMAND: option --X takes no value
//   COMMAND: option --X given twice (it takes one value)
//   COMMAND: too many arguments ('b' after A)
// Syntax: `--name value` or `--name=value`; a flag takes no value; a word that does not begin
// with `--` is positional (so `--from -1` is the value -1, and `--dt --out x` is a missing value).
// An option is given at most once unless it is declared to repeat (`--set`).
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace shearcell::cli {

struct Option {
  std::string name;   // without the dashes
  std::string value;  // what the value is called in the help ("T", "FILE"); empty: a flag
  std::string help;   // what it is, its unit and its default
  bool repeats = false;
};

class Parsed {
 public:
  const std::vector<std::string>& positional() const { return positional_; }
  bool has(const std::string& name) const { return values_.count(name) > 0; }
  std::optional<std::string> get(const std::string& name) const;  // the (last) value
  std::vector<std::string> all_of(const std::string& name) const;  // every value of a repeating option
  // Every option given (repeated values joined by a newline), for a result's /parameters.
  std::map<std::string, std::string> all() const;

 private:
  friend class Command;
  std::vector<std::string> positional_;
  std::map<std::string, std::vector<std::string>> values_;
};

class Command {
 public:
  // `name`: as the messages start ("run", "stress"); `usage`: the usage lines of the help,
  // `about`: a paragraph under them; `positional`: the most positional arguments (-1: any),
  // `positional_name`: what they are called in "too many arguments" messages.
  Command(std::string name, std::string usage, std::string about, std::vector<Option> options, int positional = -1,
          std::string positional_name = "");

  // True when `--help` (or `-h`) is among the arguments: print help() and exit 0, whatever else is given.
  static bool wants_help(const std::vector<std::string>& args);
  Parsed parse(const std::vector<std::string>& args) const;
  std::string help() const;  // usage, about, then the options formatted by Boost

 private:
  std::string name_, usage_, about_, positional_name_;
  std::vector<Option> options_;
  int positional_;
};

// A time: plain seconds ("0.5"), seconds with a unit ("0.5s") or a multiple of the run's wall
// period T_w ("0.1Tw", "Tw"). `t_w` <= 0: T_w is not defined and a value in Tw is refused.
// InputError "--OPTION = 'TEXT': ..." when it does not parse or is not finite.
double parse_time(const std::string& option, const std::string& text, double t_w);
// A comma list of times, e.g. "0.01Tw,0.1Tw,5s,2"; an empty item or list is refused.
std::vector<double> parse_time_list(const std::string& option, const std::string& text, double t_w);
// The help text of every time option.
inline constexpr const char* kTimeSyntax = "s, or with a unit: 5s, 0.1Tw (T_w = the run's wall period)";

}  // namespace shearcell::cli
