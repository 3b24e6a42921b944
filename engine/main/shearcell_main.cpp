// shearcell: the simulation program. `shearcell --help` lists the commands.
#include <unistd.h>

#include <boost/program_options.hpp>
#include <charconv>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "engine/app/commands.hpp"
#include "engine/core/error.hpp"
#include "engine/core/text.hpp"

namespace po = boost::program_options;
using namespace shearcell;

namespace {

const char* kUsage = R"(shearcell - event-driven simulation of sheared granular matter in a Couette cell

usage:
  shearcell run CONFIG.ini [--set section.key=value]... --out DIR [--until T]
      a new run into DIR (DIR/run.h5, checkpoints under DIR/checkpoints/); CONFIG may be an
      empty file (the defaults are the paper's typical cell). --until stops at simulated time T
      (default: run.start_time + run.duration).
  shearcell resume DIR [--until T] [--from-start]
      continue a run from its newest valid checkpoint; with none, it is refused (exit 4) unless
      --from-start is given, which runs it again from its start time and keeps the old run.h5 and
      checkpoints aside (run.h5.aside-K, checkpoints.aside-K)
  shearcell verify DIR
      read the whole run (every run-file chunk against its checksum, every checkpoint, the flush
      journal) and print one line: ok (exit 0) or damaged and where (exit 4)
  shearcell repair DIR
      rebuild a run file damaged at its end back to its newest checkpoint whose rows survive (the
      damaged file is kept as run.h5.damaged-K); `shearcell resume DIR` then recomputes the rest
  shearcell info DIR|FILE [--json]
      configuration, simulated time, event counts by kind, wall-log length and, for periodic
      scenes, the pressure and compressibility from the collision virial
  shearcell watch DIR [--interval S]
      a running run's status (its run.log) and last series values (its run file), every S seconds
      (default 2) until the run ends; writes nothing
  shearcell keys [--json]
      every configuration key with its unit, default and range (--json: one JSON document)
  shearcell config CONFIG.ini [--set section.key=value]... [--json]
      the resolved configuration, as `run` would store it in run.h5 (every key, derived defaults
      filled in) and the derived wall period T_w, without running; a configuration `run` refuses
      on reading gets its one line and exit status (--json: one JSON document, docs/config.md)
  shearcell --help | --version

exit status: 0 done; 2 bad input (configuration, command line, file; a run directory another
process holds); 3 the simulation cannot go on (e.g. inelastic collapse, a non-finite number); 4 a
file could not be read or written (damaged, no valid checkpoint); 75 stopped by SIGINT, SIGTERM or
SIGHUP after writing a checkpoint (requeue and `shearcell resume DIR`). SIGUSR1 writes a
checkpoint and the run goes on.
)";

// Every message goes out as one short line (engine/core/text.hpp).
int print_error(const std::string& msg, int status) {
  std::cerr << one_line("shearcell: " + msg) << "\n";
  return status;
}

int usage_error(const std::string& msg) { return print_error(msg + " (see shearcell --help)", 2); }

// --until is checked before anything is read or written (resume opens the run file for appending).
// Read as text, not by Boost, whose message would echo the whole value.
double until_value(const po::variables_map& vm) {
  const std::string text = vm["until"].as<std::string>();
  std::string_view v = text;
  if (v.size() > 1 && v[0] == '+' && v[1] != '-') v.remove_prefix(1);
  double t = 0.0;
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), t);
  if (v.empty() || ec != std::errc{} || end != v.data() + v.size())
    throw po::error("the argument (" + shown_quoted(text) + ") for option '--until' is invalid");
  if (!std::isfinite(t)) throw InputError("--until " + std::to_string(t) + ": must be a finite time in s");
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc < 2) return usage_error("missing command");
    const std::string cmd = argv[1];
    if (cmd == "--help" || cmd == "-h" || cmd == "help") {
      std::cout << kUsage;
      return 0;
    }
    if (cmd == "--version") {
      std::cout << "shearcell " << SHEARCELL_VERSION << "\n";
      return 0;
    }
    std::vector<std::string> args(argv + 2, argv + argc);
    // "--set --out DIR": Boost would take "--out" as the value; the value is missing.
    for (std::size_t i = 0; i < args.size(); ++i)
      if ((args[i] == "--set" || args[i] == "--out" || args[i] == "--until") &&
          (i + 1 == args.size() || args[i + 1].rfind("--", 0) == 0))
        return usage_error("the required argument for option '" + args[i] + "' is missing");
    if (cmd == "keys") {
      if (args.size() > 1 || (args.size() == 1 && args[0] != "--json"))
        return usage_error("keys takes no arguments but --json");
      return command_keys(std::cout, !args.empty());
    }
    if (cmd == "config") {
      po::options_description desc;
      desc.add_options()("config", po::value<std::string>())("set", po::value<std::vector<std::string>>()->composing())(
          "json", po::bool_switch());
      po::positional_options_description pos;
      pos.add("config", 1);
      po::variables_map vm;
      po::store(po::command_line_parser(args).options(desc).positional(pos).run(), vm);
      if (!vm.count("config")) return usage_error("config: missing CONFIG.ini");
      const std::vector<std::string> sets =
          vm.count("set") ? vm["set"].as<std::vector<std::string>>() : std::vector<std::string>{};
      return command_config(vm["config"].as<std::string>(), sets, vm["json"].as<bool>(), std::cout);
    }
    if (cmd == "run") {
      po::options_description desc;
      desc.add_options()("config", po::value<std::string>())("set", po::value<std::vector<std::string>>()->composing())(
          "out", po::value<std::string>())("until", po::value<std::string>());
      po::positional_options_description pos;
      pos.add("config", 1);
      po::variables_map vm;
      po::store(po::command_line_parser(args).options(desc).positional(pos).run(), vm);
      if (!vm.count("config")) return usage_error("run: missing CONFIG.ini");
      if (!vm.count("out")) return usage_error("run: missing --out DIR");
      RunOptions o;
      o.config_path = vm["config"].as<std::string>();
      if (vm.count("set")) o.overrides = vm["set"].as<std::vector<std::string>>();
      o.out_dir = vm["out"].as<std::string>();
      if (vm.count("until")) o.until = until_value(vm);
      return command_run(o);
    }
    if (cmd == "resume") {
      po::options_description desc;
      desc.add_options()("dir", po::value<std::string>())("until", po::value<std::string>())("from-start",
                                                                                              po::bool_switch());
      po::positional_options_description pos;
      pos.add("dir", 1);
      po::variables_map vm;
      po::store(po::command_line_parser(args).options(desc).positional(pos).run(), vm);
      if (!vm.count("dir")) return usage_error("resume: missing DIR");
      RunOptions o;
      o.out_dir = vm["dir"].as<std::string>();
      if (vm.count("until")) o.until = until_value(vm);
      o.from_start = vm["from-start"].as<bool>();
      return command_resume(o);
    }
    if (cmd == "verify" || cmd == "repair") {
      po::options_description desc;
      desc.add_options()("dir", po::value<std::string>());
      po::positional_options_description pos;
      pos.add("dir", 1);
      po::variables_map vm;
      po::store(po::command_line_parser(args).options(desc).positional(pos).run(), vm);
      if (!vm.count("dir")) return usage_error(cmd + ": missing DIR");
      const std::string dir = vm["dir"].as<std::string>();
      return cmd == "verify" ? command_verify(dir, std::cout) : command_repair(dir, std::cout);
    }
    if (cmd == "watch") {
      po::options_description desc;
      desc.add_options()("dir", po::value<std::string>())("interval", po::value<double>()->default_value(2.0));
      po::positional_options_description pos;
      pos.add("dir", 1);
      po::variables_map vm;
      po::store(po::command_line_parser(args).options(desc).positional(pos).run(), vm);
      if (!vm.count("dir")) return usage_error("watch: missing DIR");
      return command_watch(vm["dir"].as<std::string>(), vm["interval"].as<double>(), std::cout);
    }
    if (cmd == "info") {
      po::options_description desc;
      desc.add_options()("path", po::value<std::string>())("json", po::bool_switch());
      po::positional_options_description pos;
      pos.add("path", 1);
      po::variables_map vm;
      po::store(po::command_line_parser(args).options(desc).positional(pos).run(), vm);
      if (!vm.count("path")) return usage_error("info: missing DIR or FILE");
      return command_info(vm["path"].as<std::string>(), vm["json"].as<bool>(), std::cout);
    }
    return usage_error("unknown command " + shown_quoted(cmd) + " (commands: run, resume, verify, repair, info, watch, keys, config)");
  } catch (const po::unknown_option& e) {
    return usage_error("unrecognised option " + shown_quoted(e.get_option_name()));
  } catch (const po::error& e) {
    return usage_error(e.what());
  } catch (const InputError& e) {
    return print_error(e.what(), 2);
  } catch (const SimulationError& e) {
    return print_error(std::string("simulation stopped: ") + e.what(), 3);
  } catch (const FileError& e) {
    return print_error(e.what(), 4);
  } catch (const StateError& e) {  // a state read from a file that no run could have produced
    return print_error(e.what(), 4);
  } catch (const std::exception& e) {
    return print_error(std::string("internal error: ") + e.what(), 1);
  }
}
