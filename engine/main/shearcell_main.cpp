// shearcell: the simulation program. `shearcell --help` lists the commands.
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <cmath>
#include <string>
#include <vector>

#include "checkpoints/run_file.hpp"
#include "engine/app/commands.hpp"
#include "cli/cli.hpp"
#include "core/error.hpp"
#include "core/text.hpp"
#include "engine/scene/config.hpp"

using namespace shearcell;

namespace {

const char* kUsage = R"(shearcell - event-driven simulation of sheared granular matter in a Couette cell

usage:
  shearcell run [CONFIG.ini] [--set section.key=value]... --out DIR [--until T]
      a new run into DIR (DIR/run.h5, checkpoints under DIR/checkpoints/); without CONFIG (or
      with an empty one) every key has its default, the paper's typical cell. --until stops at
      simulated time T (default: run.start_time + run.duration).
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
  shearcell config [CONFIG.ini] [--set section.key=value]... [--json]
      the resolved configuration, as `run` would store it in run.h5 (every key, derived defaults
      filled in) and the derived wall period T_w, without running; a configuration `run` refuses
      on reading gets its one line and exit status (--json: one JSON document, docs/config.md)
  shearcell --help | --version
  shearcell COMMAND --help      every option of COMMAND with its unit and default

times (--until): plain seconds (40), 40s, or a multiple of the wall period T_w (100Tw); an option
is given once, except --set; a repeated one is refused.

exit status: 0 done; 2 bad input (configuration, command line, file; a run directory another
process holds); 3 the simulation cannot go on (e.g. inelastic collapse, a non-finite number); 4 a
file could not be read or written (damaged, no valid checkpoint); 75 stopped by SIGINT, SIGTERM or
SIGHUP after writing a checkpoint (requeue and `shearcell resume DIR`). SIGUSR1 writes a
checkpoint and the run goes on.
)";

// Every message goes out as one short line (core/text.hpp).
int print_error(const std::string& msg, int status) {
  std::cerr << one_line("shearcell: " + msg) << "\n";
  return status;
}

int usage_error(const std::string& msg) { return print_error(msg + " (see shearcell --help)", 2); }

using cli::Option;

const std::string kUntilHelp = std::string("stop at simulated time T: ") + cli::kTimeSyntax +
                               " (default: run.start_time + run.duration)";

// The command line of every command: its options, units and defaults (`shearcell COMMAND --help`).
std::optional<cli::Command> command(const std::string& cmd) {
  const Option set{"set", "KEY=VALUE",
                   "override one configuration key, section.key=value (repeatable; docs/config.md, shearcell keys)",
                   true};
  if (cmd == "run")
    return cli::Command(cmd, "  shearcell run [CONFIG.ini] [--set section.key=value]... --out DIR [--until T]",
                        "a new run into DIR (DIR/run.h5, checkpoints under DIR/checkpoints/). Without CONFIG every key "
                        "has its default (the paper's typical cell) and --set changes it.",
                        {set, {"out", "DIR", "the run directory (required; refused when it already holds a run)"},
                         {"until", "T", kUntilHelp}},
                        1, "CONFIG.ini");
  if (cmd == "resume")
    return cli::Command(cmd, "  shearcell resume DIR [--until T] [--from-start]",
                        "continue a run from its newest valid checkpoint",
                        {{"until", "T", std::string("stop at simulated time T: ") + cli::kTimeSyntax +
                                            " (default: the run's configured end)"},
                         {"from-start", "",
                          "with no valid checkpoint, run again from the start time, keeping the old run.h5 and "
                          "checkpoints aside (run.h5.aside-K, checkpoints.aside-K)"}},
                        1, "DIR");
  if (cmd == "verify")
    return cli::Command(cmd, "  shearcell verify DIR",
                        "read the whole run (every chunk against its checksum, every checkpoint, the flush journal) and "
                        "print one line: ok (exit 0) or damaged and where (exit 4)",
                        {}, 1, "DIR");
  if (cmd == "repair")
    return cli::Command(cmd, "  shearcell repair DIR",
                        "rebuild a run file damaged at its end back to its newest checkpoint whose rows survive (the "
                        "damaged file is kept as run.h5.damaged-K)",
                        {}, 1, "DIR");
  if (cmd == "info")
    return cli::Command(cmd, "  shearcell info DIR|FILE [--json]",
                        "configuration, simulated time, event counts by kind, wall-log length and, for periodic scenes, "
                        "the pressure and compressibility",
                        {{"json", "", "one JSON document instead of text"}}, 1, "DIR|FILE");
  if (cmd == "watch")
    return cli::Command(cmd, "  shearcell watch DIR [--interval S]",
                        "a running run's status, refreshed until it ends: whether a process holds it, what its run "
                        "file's last flush holds, run.log's last line; reads only",
                        {{"interval", "S", "seconds between refreshes (default 2)"}}, 1, "DIR");
  if (cmd == "keys")
    return cli::Command(cmd, "  shearcell keys [--json]", "every configuration key with its unit, default and range",
                        {{"json", "", "one JSON document instead of the table"}}, 0);
  if (cmd == "config")
    return cli::Command(cmd, "  shearcell config [CONFIG.ini] [--set section.key=value]... [--json]",
                        "the resolved configuration, as `run` would store it (derived defaults filled in), and the wall "
                        "period T_w, without running. Without CONFIG: the defaults and --set.",
                        {set, {"json", "", "one JSON document (docs/config.md)"}}, 1, "CONFIG.ini");
  return std::nullopt;
}

// --until is checked before anything is read or written (resume opens the run file for appending).
// T_w, for a time in Tw, is the configuration's (run) or the run file's (resume).
template <class WallPeriod>
double until_value(const cli::Parsed& p, WallPeriod t_w) {
  const std::string text = *p.get("until");
  const bool in_tw = text.size() >= 2 && text.compare(text.size() - 2, 2, "Tw") == 0;
  return cli::parse_time("until", text, in_tw ? t_w() : 0.0);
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
    const std::vector<std::string> args(argv + 2, argv + argc);
    const std::optional<cli::Command> c = command(cmd);
    if (!c)
      return usage_error("unknown command " + shown_quoted(cmd) +
                         " (commands: run, resume, verify, repair, info, watch, keys, config)");
    if (cli::Command::wants_help(args)) {
      std::cout << c->help();
      return 0;
    }
    const cli::Parsed p = c->parse(args);
    const auto positional = [&]() -> std::string { return p.positional().empty() ? "" : p.positional().front(); };
    if (cmd == "keys") return command_keys(std::cout, p.has("json"));
    if (cmd == "config") return command_config(positional(), p.all_of("set"), p.has("json"), std::cout);
    if (cmd == "run") {
      if (!p.has("out")) return usage_error("run: missing --out DIR");
      RunOptions o;
      o.config_path = positional();
      o.overrides = p.all_of("set");
      o.out_dir = *p.get("out");
      if (p.has("until"))
        o.until = until_value(p, [&] { return load_config(o.config_path, o.overrides).wall_period(); });
      return command_run(o);
    }
    if (p.positional().empty()) return usage_error(cmd + ": missing " + (cmd == "info" ? "DIR or FILE" : "DIR"));
    if (cmd == "resume") {
      RunOptions o;
      o.out_dir = positional();
      if (p.has("until"))
        o.until = until_value(p, [&] {
          return RunFileReader((std::filesystem::path(o.out_dir) / "run.h5").string()).header().wall_period;
        });
      o.from_start = p.has("from-start");
      return command_resume(o);
    }
    if (cmd == "verify") return command_verify(positional(), std::cout);
    if (cmd == "repair") return command_repair(positional(), std::cout);
    if (cmd == "watch") {
      double interval = 2.0;
      if (p.has("interval")) {
        interval = cli::parse_time("interval", *p.get("interval"), 0.0);
        if (!(interval > 0.0 && interval <= 3600.0))
          throw InputError("--interval = " + shown_quoted(*p.get("interval")) + ": must be a time in (0, 3600] s");
      }
      return command_watch(positional(), interval, std::cout);
    }
    return command_info(positional(), p.has("json"), std::cout);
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
