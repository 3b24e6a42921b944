// Bad input everywhere: every program and subcommand on missing, unreadable, foreign, truncated
// and future-version files, nonsense options and bad configurations. Each row of the tables below
// is one call; it must end with the documented exit status (2 bad input, 4 a file that cannot be
// read or written), exactly one line on stderr that names the offending thing (no HDF5 error
// stack, no "terminate called", no sanitizer report), nothing on stdout, no output left behind
// (no FILE, no FILE.tmp, no run.h5) and the input files unchanged.
//
// The same rows make the tables of docs/bad-input.md, with the programs' actual
// messages. To regenerate it: SHEARCELL_UPDATE_DOCS=1 test_bad_input --gtest_filter=BadInputDocs.*
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "checkpoints/h5.hpp"
#include "core/text.hpp"

namespace fs = std::filesystem;

namespace shearcell {
namespace {

// One call. `args` is shell text after the program name, run in the fixture directory; {OUT}
// becomes the row's own output path (rows/NNN/out), {CFG} the row's config.ini (holding `ini`).
struct Row {
  std::string command;  // the program and subcommand: the table it belongs to
  std::string args;
  int status;
  std::string fragment;  // must appear in the message: the offending name or value
  std::string ini = {};
  std::vector<std::pair<std::string, std::string>> files = {};  // more files in the row directory
};

const std::string kRun = "run/run.h5";

// ------------------------------------------------------------------------------- the tables

std::vector<Row> shearcell_rows() {
  std::vector<Row> r = {
      {"shearcell", "", 2, "missing command"},
      {"shearcell", "fly", 2, "'fly'"},
      {"shearcell", "--frobnicate", 2, "'--frobnicate'"},
      // run: the command line
      {"shearcell run", "run", 2, "missing --out DIR"},
      {"shearcell run", "run --set cell.nu=0.4", 2, "missing --out DIR"},
      {"shearcell run", "run empty.ini", 2, "missing --out"},
      {"shearcell run", "run empty.ini --out", 2, "option --out needs a value"},
      {"shearcell run", "run empty.ini --out {OUT} --out {OUT}2", 2, "option --out given twice"},
      {"shearcell run", "run --out {OUT} --until 1 --until 2", 2, "option --until given twice"},
      {"shearcell run", "run empty.ini empty.ini --out {OUT}", 2, "too many arguments ('empty.ini' after CONFIG.ini)"},
      {"shearcell run", "run empty.ini --frobnicate --out {OUT}", 2, "unknown option --frobnicate"},
      {"shearcell run", "run empty.ini --out {OUT} --until", 2, "option --until needs a value"},
      {"shearcell run", "run empty.ini --out {OUT} --until abc", 2, "'abc'"},
      {"shearcell run", "run empty.ini --out {OUT} --until nan", 2, "--until = 'nan'"},
      {"shearcell run", "run empty.ini --out {OUT} --until inf", 2, "--until = 'inf'"},
      {"shearcell run", "run --out {OUT} --until 5min", 2, "--until = '5min': not a time"},
      {"shearcell run", "run empty.ini --out {OUT} --until -1", 2, "--until"},
      {"shearcell run", "run empty.ini --set --out {OUT}", 2, "option --set needs a value"},
      {"shearcell run", "run empty.ini --set novalue --out {OUT}", 2, "novalue"},
      {"shearcell run", "run empty.ini --set =1 --out {OUT}", 2, "keys are written section.key"},
      // run: the configuration file and the output directory
      {"shearcell run", "run missing.ini --out {OUT}", 4, "missing.ini"},
      {"shearcell run", "run adir.h5 --out {OUT}", 4, "adir.h5"},
      {"shearcell run", "run text.h5 --out {OUT}", 2, "text.h5:1"},
      {"shearcell run", "run " + kRun + " --out {OUT}", 2, "run/run.h5:2: not a text file"},
      {"shearcell run", "run checkpoint.h5 --out {OUT}", 2, "checkpoint.h5:2: not a text file"},
      {"shearcell run", "run empty.ini --out run", 2, "--out run already holds a run"},
      {"shearcell run", "run empty.ini --out text.h5", 4, "text.h5"},
      {"shearcell run", "run empty.ini --out text.h5/sub", 4, "text.h5/sub"},
      // run: another run's state as the initial state (init.from)
      {"shearcell run", "run empty.ini --set init.from=missing --out {OUT}", 4, "init.from = missing: no such"},
      {"shearcell run", "run empty.ini --set init.from=text.h5 --out {OUT}", 4, "text.h5: not an HDF5 file"},
      {"shearcell run", "run empty.ini --set init.from=foreign.h5 --out {OUT}", 4, "not a shearcell run file"},
      {"shearcell run", "run empty.ini --set init.from=run --set particles.n=7 --out {OUT}", 2, "particles.n = 7"},
      {"shearcell run", "run empty.ini --set particles.n=1 --out {OUT}", 2, "particles.n = 1: a run needs >= 2"},
      {"shearcell run", "run empty.ini --set init.from=" + kRun + " --set init.snapshot=99 --out {OUT}", 2,
       "init.snapshot = 99"},
      // resume
      {"shearcell resume", "resume", 2, "missing DIR"},
      {"shearcell resume", "resume missing", 4, "missing: no such run directory"},
      {"shearcell resume", "resume text.h5", 4, "text.h5: not a directory"},
      {"shearcell resume", "resume adir.h5", 4, "adir.h5/run.h5: no run here"},
      {"shearcell resume", "resume textdir", 4, "textdir/run.h5: not an HDF5 file"},
      {"shearcell resume", "resume foreigndir", 4, "foreigndir/run.h5: not a shearcell run file"},
      {"shearcell resume", "resume trunc", 4, "trunc/run.h5: cannot open (file truncated)"},
      {"shearcell resume", "resume v99", 4, "v99/run.h5: run file format version 99"},
      {"shearcell resume", "resume ck99", 4, "format version 99"},
      {"shearcell resume", "resume ckptdir", 4, "ckptdir/run.h5: not a shearcell run file"},
      {"shearcell resume", "resume otherrun", 4, "otherrun/run.h5: its configuration is not the one checkpoint ckpt-"},
      {"shearcell resume", "resume otherbins", 4, "otherbins/run.h5: it has 0 profile y bins, the configuration gives"},
      {"shearcell resume", "resume run run", 2, "too many arguments"},
      {"shearcell resume", "resume run --frobnicate", 2, "unknown option --frobnicate"},
      {"shearcell resume", "resume run --out {OUT}", 2, "unknown option --out"},
      {"shearcell resume", "resume run --until", 2, "option --until needs a value"},
      {"shearcell resume", "resume run --until abc", 2, "'abc'"},
      {"shearcell resume", "resume run --until nan", 2, "--until = 'nan'"},
      {"shearcell resume", "resume run --until 1x", 2, "--until = '1x': not a time"},
      {"shearcell resume", "resume run --until -inf", 2, "--until = '-inf'"},
      {"shearcell resume", "resume run --until 1e20", 2, "--until 1e+20: beyond the"},
      // info
      {"shearcell watch", "watch", 2, "missing DIR"},
      {"shearcell watch", "watch missing", 4, "missing: no such run directory"},
      {"shearcell watch", "watch text.h5", 4, "text.h5: no such run directory"},
      {"shearcell watch", "watch trunc", 4, "trunc/run.h5"},
      {"shearcell watch", "watch run --interval 0", 2, "--interval = '0': must be a time in (0, 3600] s"},
      {"shearcell info", "info", 2, "missing DIR or FILE"},
      {"shearcell info", "info missing.h5", 4, "missing.h5: cannot open (no such file)"},
      {"shearcell info", "info adir.h5", 4, "adir.h5/run.h5"},
      {"shearcell info", "info text.h5", 4, "text.h5: not an HDF5 file"},
      {"shearcell info", "info zero.h5", 4, "zero.h5: not an HDF5 file"},
      {"shearcell info", "info foreign.h5", 4, "foreign.h5: not a shearcell run file"},
      {"shearcell info", "info trunc/run.h5", 4, "trunc/run.h5: cannot open (file truncated)"},
      {"shearcell info", "info trunc", 4, "trunc/run.h5"},
      {"shearcell info", "info v99/run.h5", 4, "v99/run.h5: run file format version 99"},
      {"shearcell info", "info checkpoint.h5", 4, "checkpoint.h5: not a shearcell run file"},
      {"shearcell info", "info ckptdir", 4, "ckptdir/run.h5: not a shearcell run file"},
      {"shearcell info", "info run run", 2, "too many arguments"},
      {"shearcell info", "info run --frobnicate", 2, "unknown option --frobnicate"},
      {"shearcell info", "info run --json=yes", 2, "option --json takes no value"},
      {"shearcell info", "info run --json --json", 2, "option --json given twice"},
      // keys
      {"shearcell keys", "keys extra", 2, "keys: takes no arguments, not 'extra'"},
      {"shearcell keys", "keys --json extra", 2, "keys: takes no arguments, not 'extra'"},
      {"shearcell keys", "keys --frobnicate", 2, "unknown option --frobnicate (valid: --json, --help)"},
      // config: the resolved configuration, checked as `run` checks it
      {"shearcell config", "config missing.ini", 4, "missing.ini"},
      {"shearcell config", "config adir.h5 --json", 4, "adir.h5"},
      {"shearcell config", "config " + kRun + " --json", 2, "run/run.h5:2: not a text file"},
      {"shearcell config", "config empty.ini empty.ini", 2, "too many arguments"},
      {"shearcell config", "config empty.ini --frobnicate", 2, "unknown option --frobnicate"},
      {"shearcell config", "config empty.ini --json=yes", 2, "option --json takes no value"},
      {"shearcell config", "config empty.ini --set", 2, "option --set needs a value"},
      {"shearcell config", "config empty.ini --set novalue --json", 2, "novalue"},
      {"shearcell config", "config empty.ini --set top.omeg=1 --json", 2, "unknown key top.omeg = 1"},
      {"shearcell config", "config empty.ini --set cell.nu=nan --json", 2, "cell.nu = nan"},
      {"shearcell config", "config empty.ini --set bottom.angular_frequency=0 --json", 2,
       "bottom.angular_frequency = 0"},
      {"shearcell config", "config {CFG} --json", 2, "unknown section [botom]", "[botom]\nmode = fixed\n"},
      {"shearcell config", "config {CFG}", 2, "include cycle", "include = a.ini\n", {{"a.ini", "include = config.ini\n"}}},
  };
  return r;
}

// The configuration through `shearcell run`: one row per kind of mistake (the library's own
// table in tests/test_config.cpp covers every key).
std::vector<Row> config_rows() {
  const std::string cmd = "shearcell run: configuration";
  const std::string run = "run {CFG} --out {OUT}";
  std::vector<Row> r = {
      // not finite
      {cmd, run, 2, "cell.nu = nan", "[cell]\nnu = nan\n"},
      {cmd, run, 2, "run.duration = inf", "[run]\nduration = inf\n"},
      {cmd, run, 2, "bottom.phase = -inf", "[bottom]\nphase = -inf\n"},
      {cmd, run, 2, "top.omega = 1e999", "[top]\nomega = 1e999\n"},
      // wrong type
      {cmd, run, 2, "particles.n = 2.5", "[particles]\nn = 2.5\n"},
      {cmd, run, 2, "particles.n = abc", "[particles]\nn = abc\n"},
      {cmd, run, 2, "run.seed = -1", "[run]\nseed = -1\n"},
      {cmd, run, 2, "top.omega = fast", "[top]\nomega = fast\n"},
      {cmd, run, 2, "run.duration = 1 s", "[run]\nduration = 1 s\n"},
      {cmd, run, 2, "run.duration = ''", "[run]\nduration =\n"},
      {cmd, run, 2, "cell.geometry = annulus", "[cell]\ngeometry = annulus\n"},
      {cmd, run, 2, "bottom.mode = oscilating", "[bottom]\nmode = oscilating\n"},
      {cmd, run, 2, "output.log_walls = top,side", "[output]\nlog_walls = top,side\n"},
      {cmd, run, 2, "cell.box = 10,x,10", "[cell]\ngeometry = periodic\nbox = 10,x,10\n"},
      // out of range
      {cmd, run, 2, "cell.nu = 0.74", "[cell]\nnu = 0.74\n"},
      {cmd, run, 2, "cell.nu = -0.1", "[cell]\nnu = -0.1\n"},
      {cmd, run, 2, "particles.n = 0", "[particles]\nn = 0\n"},
      {cmd, run, 2, "particles.n = 3000000000", "[particles]\nn = 3000000000\n"},
      {cmd, run, 2, "particles.epsilon = 1.1", "[particles]\nepsilon = 1.1\n"},
      {cmd, run, 2, "bottom.amplitude = -1", "[bottom]\namplitude = -1\n"},
      {cmd, run, 2, "run.root_tolerance = 0.01", "[run]\nroot_tolerance = 0.01\n"},
      {cmd, run, 2, "run.checkpoint_keep = 0", "[run]\ncheckpoint_keep = 0\n"},
      {cmd, run, 2, "output.ybins = 0", "[output]\nybins = 0\n"},
      {cmd, run, 2, "cell.r_outer = 9", "[cell]\nr_outer = 9\n"},
      {cmd, run, 2, "particles.d_min = 1.2", "[particles]\nd_min = 1.2\n"},
      // unknown names
      {cmd, run, 2, "run.sed", "[run]\nsed = 1\n"},
      {cmd, run, 2, "[botom]", "[botom]\nmode = fixed\n"},
      {cmd, run, 2, "seed", "seed = 1\n"},
      // malformed lines, duplicates
      {cmd, run, 2, "seed 1", "[run]\nseed 1\n"},
      {cmd, run, 2, "[run", "[run\nseed = 1\n"},
      {cmd, run, 2, "[]", "[]\n"},
      {cmd, run, 2, "= 1", "[run]\n= 1\n"},
      // invisible characters: a leading byte-order mark, a no-break space in a number
      {cmd, run, 2, "config.ini:1: starts with a UTF-8 byte-order mark (\\xEF\\xBB\\xBF)",
       "\xEF\xBB\xBF[cell]\nnu = 0.4\n"},
      {cmd, run, 2, "cell.nu = 0.4<U+00A0>0",
       "[cell]\nnu = 0.4\xC2\xA0"
       "0\n"},
      {cmd, run, 2, "run.seed", "[run]\nseed = 1\nseed = 2\n"},
      // includes
      {cmd, run, 4, "nowhere.ini", "include = nowhere.ini\n"},
      {cmd, run, 2, "include cycle", "include = a.ini\n", {{"a.ini", "include = config.ini\n"}}},
      {cmd, run, 2, "include cycle", "include = config.ini\n"},
      {cmd, run, 2, "include = a.ini", "[run]\nseed = 1\ninclude = a.ini\n", {{"a.ini", "[run]\nseed = 2\n"}}},
      {cmd, run, 2, "bad.ini", "include = bad.ini\n", {{"bad.ini", "[bottom]\namplitude = -1\n"}}},
      // infeasible packing
      {cmd, run, 2, "infeasible packing", "[cell]\nnu = 0.72\nr_inner = 3\nr_outer = 7\n[particles]\nn = 300\n"},
      {cmd, run, 2, "infeasible packing", "[cell]\nheight = 3\n"},
      {cmd, run, 2, "infeasible packing", "[cell]\ngeometry = periodic\nbox = 4,4,4\n"},
      // --set
      {cmd, "run empty.ini --set cell.nu=nan --out {OUT}", 2, "cell.nu = nan"},
      {cmd, "run empty.ini --set particles.n=abc --out {OUT}", 2, "particles.n = abc"},
      {cmd, "run empty.ini --set cell.nonsense=1 --out {OUT}", 2, "cell.nonsense"},
      {cmd, "run empty.ini --set botom.mode=fixed --out {OUT}", 2, "botom.mode"},
  };
  return r;
}

// shearcell-analyze: the same bad files for every subcommand, then each one's options.
std::vector<Row> analyze_rows() {
  std::vector<Row> r = {
      {"shearcell-analyze", "", 2, "missing subcommand"},
      {"shearcell-analyze", "frobnicate " + kRun, 2, "'frobnicate'"},
      {"shearcell-analyze", "--frobnicate", 2, "'--frobnicate'"},
  };
  struct BadFile {
    std::string path, fragment;
  };
  const std::vector<BadFile> bad_files = {
      {"missing.h5", "missing.h5: no such"},
      {"adir.h5", "adir.h5/run.h5: no such"},
      {"text.h5", "text.h5: not an HDF5 file"},
      {"zero.h5", "zero.h5: not an HDF5 file"},
      {"foreign.h5", "foreign.h5: "},
      {"trunc/run.h5", "trunc/run.h5: cannot open (file truncated)"},
      {"v99/run.h5", "v99/run.h5: run file format version 99"},
      {"checkpoint.h5", "checkpoint.h5: "},
  };
  for (const std::string sub : {"stress", "nfit", "widths", "corr", "energy", "profiles"}) {
    const std::string cmd = "shearcell-analyze " + sub;
    r.push_back({cmd, sub + " --out {OUT}.h5", 2, sub + ": no run file given"});
    r.push_back({cmd, sub + " " + kRun + " " + kRun + " --out {OUT}.h5", 2, "exactly one run file (2 given)"});
    for (const BadFile& f : bad_files) r.push_back({cmd, sub + " " + f.path + " --out {OUT}.h5", 2, f.fragment});
    r.push_back({cmd, sub + " " + kRun + " --frobnicate 1 --out {OUT}.h5", 2, "unknown option --frobnicate"});
    r.push_back({cmd, sub + " " + kRun + " --out", 2, "--out needs a value"});
    r.push_back({cmd, sub + " " + kRun + " --out ''", 2, "--out needs a file name"});
    r.push_back({cmd, sub + " " + kRun + " --summary xml --out {OUT}.h5", 2, "--summary = 'xml'"});
    r.push_back({cmd, sub + " " + kRun, 2, "--out FILE is required"});
    r.push_back({cmd, sub + " " + kRun + " --out {OUT}/no/x.h5", 4, "does not exist"});
    r.push_back({cmd, sub + " " + kRun + " --out text.h5/x.h5", 4, "text.h5 is not a directory"});
    r.push_back(
        {cmd, sub + " " + kRun + " --out adir.h5", 4, "adir.h5: cannot write the result: --out is a directory"});
    r.push_back({cmd, sub + " " + kRun + " --out " + kRun, 2, "run/run.h5: --out is the input run/run.h5"});
    r.push_back({cmd, sub + " " + kRun + " --out result99.h5", 2, "result99.h5: --out already exists"});
    r.push_back({cmd, sub + " " + kRun + " --force --out checkpoint.h5", 2, "--out is a shearcell checkpoint"});
  }
  const std::string R = kRun + " ";
  const std::vector<Row> options = {
      // stress (and the binning options corr and nfit share)
      {"shearcell-analyze stress", "stress " + R + "--wall side --out {OUT}.h5", 2, "--wall = 'side'"},
      {"shearcell-analyze stress", "stress " + R + "--wall --out {OUT}.h5", 2, "--wall needs a value"},
      {"shearcell-analyze stress", "stress " + R + "--glued maybe --out {OUT}.h5", 2, "--glued = 'maybe'"},
      {"shearcell-analyze stress", "stress " + R + "--sensors square:0 --out {OUT}.h5", 2, "square:0"},
      {"shearcell-analyze stress", "stress " + R + "--sensors square:-1 --out {OUT}.h5", 2, "square:-1"},
      {"shearcell-analyze stress", "stress " + R + "--sensors square:nan --out {OUT}.h5", 2, "square:nan"},
      {"shearcell-analyze stress", "stress " + R + "--sensors square:inf --out {OUT}.h5", 2, "square:inf"},
      {"shearcell-analyze stress", "stress " + R + "--sensors square:abc --out {OUT}.h5", 2, "'abc' is not a number"},
      {"shearcell-analyze stress", "stress " + R + "--sensors square: --out {OUT}.h5", 2, "'square:'"},
      {"shearcell-analyze stress", "stress " + R + "--sensors square:30 --out {OUT}.h5", 2, "square:30"},
      {"shearcell-analyze stress", "stress " + R + "--sensors sector:0 --out {OUT}.h5", 2, "sector:0"},
      {"shearcell-analyze stress", "stress " + R + "--sensors sector:-3 --out {OUT}.h5", 2, "sector:-3"},
      {"shearcell-analyze stress", "stress " + R + "--sensors sector:1.5 --out {OUT}.h5", 2, "'1.5' is not an integer"},
      {"shearcell-analyze stress", "stress " + R + "--sensors sector:99999999999 --out {OUT}.h5", 2, "'99999999999'"},
      {"shearcell-analyze stress", "stress " + R + "--sensors ring:0 --out {OUT}.h5", 2, "ring:0"},
      {"shearcell-analyze stress", "stress " + R + "--sensors ring:abc --out {OUT}.h5", 2, "'abc' is not an integer"},
      {"shearcell-analyze stress", "stress " + R + "--sensors hex:3 --out {OUT}.h5", 2, "'hex:3'"},
      {"shearcell-analyze stress", "stress " + R + "--sensors wall:3 --out {OUT}.h5", 2, "'wall:3'"},
      {"shearcell-analyze stress", "stress " + R + "--wall inner --sensors square:1.09 --out {OUT}.h5", 2,
       "inner wall"},
      {"shearcell-analyze stress", "stress " + R + "--from nan --out {OUT}.h5", 2, "--from = 'nan'"},
      {"shearcell-analyze stress", "stress " + R + "--from inf --out {OUT}.h5", 2, "--from = 'inf'"},
      {"shearcell-analyze stress", "stress " + R + "--from abc --out {OUT}.h5", 2, "--from = 'abc'"},
      {"shearcell-analyze stress", "stress " + R + "--from -1 --out {OUT}.h5", 2, "--from = -1 s"},
      {"shearcell-analyze stress", "stress " + R + "--to 99 --out {OUT}.h5", 2, "--to = 99 s"},
      {"shearcell-analyze stress", "stress " + R + "--from 0.03 --to 0.01 --out {OUT}.h5", 2, "[0.03, 0.01)"},
      {"shearcell-analyze stress", "stress " + R + "--dt 0 --out {OUT}.h5", 2, "--dt = 0"},
      {"shearcell-analyze stress", "stress " + R + "--dt -0.1 --out {OUT}.h5", 2, "--dt = -0.1"},
      {"shearcell-analyze stress", "stress " + R + "--dt nan --out {OUT}.h5", 2, "--dt = 'nan'"},
      {"shearcell-analyze stress", "stress " + R + "--dt inf --out {OUT}.h5", 2, "--dt = 'inf'"},
      {"shearcell-analyze stress", "stress " + R + "--dt= --out {OUT}.h5", 2, "--dt = ''"},
      {"shearcell-analyze stress", "stress " + R + "--dt 1 --out {OUT}.h5", 2, "--dt = 1 s"},
      {"shearcell-analyze stress", "stress " + R + "--dt 1e-9 --out {OUT}.h5", 2, "too many stress values"},
      {"shearcell-analyze stress", "stress " + R + "--dt 1e-300 --out {OUT}.h5", 2, "--dt = 1e-300 s"},
      {"shearcell-analyze stress", "stress " + R + "--dt 5min --out {OUT}.h5", 2, "--dt = '5min': not a time"},
      {"shearcell-analyze stress", "stress " + R + "--dt 0.1Tws --out {OUT}.h5", 2, "--dt = '0.1Tws': not a time"},
      {"shearcell-analyze stress", "stress " + R + "--wall top --wall bottom --out {OUT}.h5", 2,
       "option --wall given twice"},
      {"shearcell-analyze stress", "stress " + R + "--bins 0 --out {OUT}.h5", 2, "--bins = 0"},
      {"shearcell-analyze stress", "stress " + R + "--bins -1 --out {OUT}.h5", 2, "--bins = -1"},
      {"shearcell-analyze stress", "stress " + R + "--bins 1.5 --out {OUT}.h5", 2, "--bins = '1.5'"},
      {"shearcell-analyze stress", "stress " + R + "--bins 2000000000 --out {OUT}.h5", 2, "--bins = 2000000000"},
      {"shearcell-analyze stress", "stress " + R + "--fit wobble --out {OUT}.h5", 2, "--fit = 'wobble'"},
      {"shearcell-analyze stress", "stress " + R + "--no-series=1 --out {OUT}.h5", 2, "--no-series takes no value"},
      // nfit
      {"shearcell-analyze nfit", "nfit " + R + "--component wobble --out {OUT}.h5", 2, "--component = 'wobble'"},
      {"shearcell-analyze nfit", "nfit " + R + "--fit mle --out {OUT}.h5", 2, "unknown option --fit"},
      {"shearcell-analyze nfit", "nfit " + R + "--sensors sector:-3 --out {OUT}.h5", 2, "sector:-3"},
      {"shearcell-analyze nfit", "nfit " + R + "--dt nan --out {OUT}.h5", 2, "--dt = 'nan'"},
      // widths
      {"shearcell-analyze widths", "widths " + R + "--sectors 0 --out {OUT}.h5", 2, "sector count 0"},
      {"shearcell-analyze widths", "widths " + R + "--sectors -3 --out {OUT}.h5", 2, "sector count -3"},
      {"shearcell-analyze widths", "widths " + R + "--sectors abc --out {OUT}.h5", 2, "--sectors = 'abc'"},
      {"shearcell-analyze widths", "widths " + R + "--sectors '' --out {OUT}.h5", 2, "--sectors = ''"},
      {"shearcell-analyze widths", "widths " + R + "--sectors 2,,4 --out {OUT}.h5", 2, "--sectors = ''"},
      {"shearcell-analyze widths", "widths " + R + "--sectors 5-2 --out {OUT}.h5", 2, "range 5-2"},
      {"shearcell-analyze widths", "widths " + R + "--sectors 2-99999999 --out {OUT}.h5", 2, "range 2-99999999"},
      {"shearcell-analyze widths", "widths " + R + "--sectors 8,4 --out {OUT}.h5", 2, "--sectors = '8,4'"},
      {"shearcell-analyze widths", "widths " + R + "--sectors 4,4 --out {OUT}.h5", 2, "--sectors = '4,4'"},
      {"shearcell-analyze widths", "widths " + R + "--dts '' --out {OUT}.h5", 2, "--dts = ''"},
      {"shearcell-analyze widths", "widths " + R + "--dts 0 --out {OUT}.h5", 2, "--dt = 0"},
      {"shearcell-analyze widths", "widths " + R + "--dts -1Tw --out {OUT}.h5", 2, "--dt = -"},
      {"shearcell-analyze widths", "widths " + R + "--dts nanTw --out {OUT}.h5", 2, "--dts = 'nanTw'"},
      {"shearcell-analyze widths", "widths " + R + "--dts abc --out {OUT}.h5", 2, "--dts = 'abc'"},
      {"shearcell-analyze widths", "widths " + R + "--dts 1Tw,0.1Tw --out {OUT}.h5", 2, "--dts = '1Tw,0.1Tw'"},
      {"shearcell-analyze widths", "widths " + R + "--dts 0.001,0.001 --out {OUT}.h5", 2, "--dts = '0.001,0.001'"},
      {"shearcell-analyze widths", "widths " + R + "--dts 1 --out {OUT}.h5", 2, "--dt = 1 s"},
      {"shearcell-analyze widths", "widths " + R + "--dts 1e-300 --out {OUT}.h5", 2, "--dt = 1e-300 s"},
      {"shearcell-analyze widths", "widths " + R + "--threads -1 --out {OUT}.h5", 2, "--threads = -1"},
      {"shearcell-analyze widths", "widths " + R + "--threads 100000 --out {OUT}.h5", 2, "--threads = 100000"},
      {"shearcell-analyze widths", "widths " + R + "--threads abc --out {OUT}.h5", 2, "--threads = 'abc'"},
      {"shearcell-analyze widths", "widths " + R + "--sensors sector:4 --out {OUT}.h5", 2,
       "--sectors LIST instead of --sensors"},
      {"shearcell-analyze widths", "widths " + R + "--dt 0.01 --out {OUT}.h5", 2, "--dts LIST instead of --dt"},
      {"shearcell-analyze widths", "widths " + R + "--to 99 --out {OUT}.h5", 2, "--to = 99 s"},
      // corr
      {"shearcell-analyze corr", "corr " + R + "--max-lag -1 --out {OUT}.h5", 2, "--max-lag = -1"},
      {"shearcell-analyze corr", "corr " + R + "--max-lag nan --out {OUT}.h5", 2, "--max-lag = 'nan'"},
      {"shearcell-analyze corr", "corr " + R + "--max-lag abc --out {OUT}.h5", 2, "--max-lag = 'abc'"},
      {"shearcell-analyze corr", "corr " + R + "--max-lag 1Twx --out {OUT}.h5", 2, "--max-lag = '1Twx': not a time"},
      {"shearcell-analyze corr", "corr " + R + "--max-lag 999 --out {OUT}.h5", 2, "--max-lag = 999 s"},
      {"shearcell-analyze corr", "corr " + R + "--sensors ring:abc --out {OUT}.h5", 2, "'ring:abc'"},
      {"shearcell-analyze corr", "corr " + R + "--fit mle --out {OUT}.h5", 2, "unknown option --fit"},
      // energy
      {"shearcell-analyze energy", "energy " + R + "--steady-fraction 0 --out {OUT}.h5", 2, "--steady-fraction = 0"},
      {"shearcell-analyze energy", "energy " + R + "--steady-fraction 1.5 --out {OUT}.h5", 2,
       "--steady-fraction = 1.5"},
      {"shearcell-analyze energy", "energy " + R + "--steady-fraction nan --out {OUT}.h5", 2,
       "--steady-fraction = 'nan'"},
      {"shearcell-analyze energy", "energy " + R + "--smooth -1 --out {OUT}.h5", 2, "--smooth = -1"},
      {"shearcell-analyze energy", "energy " + R + "--smooth abc --out {OUT}.h5", 2, "--smooth = 'abc'"},
      {"shearcell-analyze energy", "energy " + R + "--wall top --out {OUT}.h5", 2, "unknown option --wall"},
      {"shearcell-analyze energy", "energy " + R + "--out run/checkpoints/ckpt-000002.h5", 2,
       "inside a shearcell run's checkpoints/"},
      {"shearcell-analyze energy", "energy " + R + "--out run/run.h5.journal", 2, "flush journal of the input"},
      // profiles
      {"shearcell-analyze profiles", "profiles " + R + "--source wobble --out {OUT}.h5", 2, "--source = 'wobble'"},
      {"shearcell-analyze profiles", "profiles " + R + "--source online --ybins 3 --out {OUT}.h5", 2,
       "--source snapshots only"},
      {"shearcell-analyze profiles", "profiles " + R + "--source snapshots --ybins 0 --out {OUT}.h5", 2, "--ybins = 0"},
      {"shearcell-analyze profiles", "profiles " + R + "--source snapshots --rbins -1 --out {OUT}.h5", 2,
       "--rbins = -1"},
      {"shearcell-analyze profiles", "profiles " + R + "--source snapshots --ybins 99999999 --out {OUT}.h5", 2,
       "--ybins = 99999999"},
      {"shearcell-analyze profiles", "profiles " + R + "--source snapshots --window 0 --out {OUT}.h5", 2,
       "--window = '0'"},
      {"shearcell-analyze profiles", "profiles " + R + "--source snapshots --window -1 --out {OUT}.h5", 2,
       "--window = '-1'"},
      {"shearcell-analyze profiles", "profiles " + R + "--source snapshots --window nan --out {OUT}.h5", 2,
       "--window = 'nan'"},
      {"shearcell-analyze profiles", "profiles " + R + "--source snapshots --window 1,2 --out {OUT}.h5", 2,
       "--window = '1,2'"},
      {"shearcell-analyze profiles", "profiles " + R + "--source snapshots --window 1 --out {OUT}.h5", 2,
       "--window 1 s"},
      {"shearcell-analyze profiles", "profiles " + R + "--from 99 --out {OUT}.h5", 2, "[99, 0.06)"},
      // fit
      {"shearcell-analyze fit", "fit --out {OUT}.h5", 2, "fit: no run file given"},
      {"shearcell-analyze fit", "fit wobble " + R + "--out {OUT}.h5", 2, "kind 'wobble'"},
      {"shearcell-analyze fit", "fit bagnold --out {OUT}.h5", 2, "fit: no run file given"},
      {"shearcell-analyze fit", "fit bagnold " + R + "--out {OUT}.h5", 2, "1 points"},
      {"shearcell-analyze fit", "fit bagnold " + R + R + "--x nokey.x --out {OUT}.h5", 2, "'nokey.x'"},
      {"shearcell-analyze fit", "fit bagnold " + R + R + "--x cell.geometry --out {OUT}.h5", 2,
       "cell.geometry = 'couette'"},
      {"shearcell-analyze fit", "fit bagnold " + R + R + "--steady-fraction 0 --out {OUT}.h5", 2,
       "--steady-fraction = 0"},
      {"shearcell-analyze fit", "fit bagnold " + R + R + "--wall side --out {OUT}.h5", 2, "--wall = 'side'"},
      {"shearcell-analyze fit", "fit bagnold " + R + R + "--frobnicate 1 --out {OUT}.h5", 2,
       "unknown option --frobnicate"},
      {"shearcell-analyze fit", "fit bagnold " + R + R + "--out {OUT}/no/x.h5", 4, "does not exist"},
      {"shearcell-analyze fit", "fit bagnold " + R + R + "--out " + kRun, 2, "--out is the input"},
      // export
      {"shearcell-analyze export", "export --out {OUT}.csv", 2, "exactly one file (0 given)"},
      {"shearcell-analyze export", "export " + R + R + "--out {OUT}.csv", 2, "exactly one file (2 given)"},
      {"shearcell-analyze export", "export " + kRun, 2, "--out FILE is required"},
      {"shearcell-analyze export", "export " + R + "--out ''", 2, "--out needs a file name"},
      {"shearcell-analyze export", "export " + R + "--out", 2, "--out needs a value"},
      {"shearcell-analyze export", "export " + R + "--dataset /nothing --out {OUT}.csv", 2, "'/nothing'"},
      {"shearcell-analyze export", "export " + R + "--dataset / --out {OUT}.csv", 2, "group '/'"},
      {"shearcell-analyze export", "export " + R + "--xdmf --dataset /series --out {OUT}.xdmf", 2,
       "--dataset does not apply"},
      {"shearcell-analyze export", "export " + R + "--xdmf=1 --out {OUT}.xdmf", 2, "--xdmf takes no value"},
      {"shearcell-analyze export", "export " + R + "--format pdb --out {OUT}.pdb", 2,
       "must be csv, extxyz, lammps-dump, xdmf, vtu or walls"},
      {"shearcell-analyze export", "export " + R + "--xdmf --format vtu --out {OUT}.pvd", 2, "contradicts it"},
      {"shearcell-analyze export", "export " + R + "--format vtu --out {OUT}.vtu", 2, "must end in .pvd"},
      {"shearcell-analyze export", "export " + R + "--format walls --out {OUT}.vtk", 2, "must end in .vtk.series"},
      {"shearcell-analyze export", "export " + R + "--frobnicate --out {OUT}.csv", 2, "unknown option --frobnicate"},
      {"shearcell-analyze export", "export " + R + "--out {OUT}/no/x.csv", 4, "does not exist"},
      {"shearcell-analyze export", "export " + R + "--out " + kRun, 2, "--out is the input"},
      {"shearcell-analyze export", "export " + R + "--xdmf --force --out checkpoint.h5", 2,
       "--out is a shearcell checkpoint"},
      {"shearcell-analyze export", "export " + R + "--out result99.h5", 2, "--out already exists"},
      {"shearcell-analyze export", "export " + R + "--out adir.h5", 4,
       "adir.h5: cannot write the result: --out is a directory"},
      {"shearcell-analyze export", "export result99.h5 --dataset /energy --out {OUT}.csv", 2,
       "result99.h5: result file format version 99"},
      {"shearcell-analyze export", "export foreign.h5 --xdmf --out {OUT}.xdmf", 2,
       "foreign.h5: not a shearcell run file"},
      {"shearcell-analyze export", "export checkpoint.h5 --xdmf --out {OUT}.xdmf", 2,
       "checkpoint.h5: not a shearcell run file"},
  };
  r.insert(r.end(), options.begin(), options.end());
  for (const BadFile& f : bad_files) {
    r.push_back({"shearcell-analyze fit", "fit bagnold " + R + f.path + " --out {OUT}.h5", 2, f.fragment});
    r.push_back({"shearcell-analyze export", "export " + f.path + " --out {OUT}.csv", 2, f.fragment});
  }
  return r;
}

std::vector<Row> all_rows() {
  std::vector<Row> r = shearcell_rows();
  const std::vector<Row> c = config_rows(), a = analyze_rows();
  r.insert(r.end(), c.begin(), c.end());
  r.insert(r.end(), a.begin(), a.end());
  return r;
}

// --------------------------------------------------------------------------------- running

struct Outcome {
  int status = -1;
  std::string out, err;
  std::string input;              // the call as shown in the table (paths relative to the fixture)
  std::vector<std::string> left;  // files the failed call left in its row directory
};

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

void spit(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

void replace_all(std::string& s, const std::string& from, const std::string& to) {
  for (std::size_t p = 0; (p = s.find(from, p)) != std::string::npos; p += to.size()) s.replace(p, from.size(), to);
}

// A table cell: newlines as ⏎, invisible characters (a BOM, a no-break space) escaped as in the
// programs' messages.
std::string cell(std::string s) {
  replace_all(s, "|", "\\|");
  std::string out;
  for (std::size_t start = 0, nl = 0; nl != std::string::npos; start = nl + 1) {
    nl = s.find('\n', start);
    out += text_detail::escaped(s.substr(start, nl == std::string::npos ? nl : nl - start), s.size() * 12);
    if (nl != std::string::npos) out += "⏎";
  }
  return "`` " + out + " ``";
}

class BadInput : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("shearcell_bad_input_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const fs::path d = dir_;
    spit(d / "empty.ini", "");
    // A real (short) run: the bottom wall period T_w = 2 pi / 2300 s makes the default
    // averaging times of every subcommand fit into its 0.06 s.
    const std::string cmd = "cd " + d.string() + " && SHEARCELL_NO_FSYNC=1 " + bin("shearcell") +
                            " run empty.ini --set run.duration=0.06 --set bottom.angular_frequency=2300"
                            " --set output.snapshot_dt=0.01 --out run > run.log 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(d / "run.log");
    ASSERT_TRUE(fs::exists(d / "run/run.h5"));
    fs::path newest;
    for (const auto& e : fs::directory_iterator(d / "run/checkpoints"))
      if (e.path().extension() == ".h5" && (newest.empty() || e.path().filename() > newest.filename()))
        newest = e.path();
    ASSERT_FALSE(newest.empty());
    fs::copy_file(newest, d / "checkpoint.h5");
    spit(d / "text.h5", "this is not an HDF5 file\n");
    spit(d / "zero.h5", "");
    fs::create_directories(d / "adir.h5");
    {
      h5::File f = h5::File::create(d / "foreign.h5");
      f.root().write_dataset<double>("data", std::vector<double>{1, 2, 3});
      f.close();
    }
    const auto run_copy = [&](const std::string& name) {
      fs::copy(d / "run", d / name, fs::copy_options::recursive);
      return d / name;
    };
    {
      const std::string whole = slurp(d / "run/run.h5");
      spit(run_copy("trunc") / "run.h5", whole.substr(0, whole.size() / 2));
    }
    {
      h5::File f = h5::File::open_write(run_copy("v99") / "run.h5");
      f.root().set_attr("format_version", 99);
      f.close();
    }
    for (const auto& e : fs::directory_iterator(run_copy("ck99") / "checkpoints")) {
      h5::File f = h5::File::open_write(e.path());
      f.root().set_attr("format_version", 99);
      f.close();
    }
    {
      // A run file from another run (its configuration differs), and one whose profile bins are
      // not the configuration's (damaged: the y-bin datasets gone).
      h5::File f = h5::File::open_write(run_copy("otherrun") / "run.h5");
      f.root().set_attr("config", f.root().attr_string("config") + "# another run\n");
      f.close();
      h5::File g = h5::File::open_write(run_copy("otherbins") / "run.h5");
      h5::Group profiles = g.group("/profiles");
      for (const char* name : {"y_nu", "y_vtheta", "y_vtheta_scaled", "y_d", "y_count"}) profiles.remove(name);
      g.close();
    }
    fs::copy_file(d / "checkpoint.h5", run_copy("ckptdir") / "run.h5", fs::copy_options::overwrite_existing);
    fs::copy_file(d / "text.h5", run_copy("textdir") / "run.h5", fs::copy_options::overwrite_existing);
    fs::copy_file(d / "foreign.h5", run_copy("foreigndir") / "run.h5", fs::copy_options::overwrite_existing);
    // An analysis result of a future format.
    const std::string energy = "cd " + d.string() + " && " + bin("shearcell-analyze") +
                               " energy run/run.h5 --out result99.h5 > energy.log 2>&1";
    ASSERT_EQ(std::system(energy.c_str()), 0) << slurp(d / "energy.log");
    {
      h5::File f = h5::File::open_write(d / "result99.h5");
      f.root().set_attr("result_format_version", 99);
      f.close();
    }
    fs::remove(d / "run.log");
    fs::remove(d / "energy.log");
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static std::string bin(const std::string& program) { return std::string(SHEARCELL_BIN_DIR) + "/" + program; }

  // Every input file of the fixture with its content: a bad call must change none of them.
  static std::map<std::string, std::string> fixture_state() {
    std::map<std::string, std::string> s;
    for (const auto& e : fs::recursive_directory_iterator(dir_)) {
      const std::string rel = fs::relative(e.path(), dir_).string();
      if (rel.rfind("rows", 0) == 0 || rel.rfind("capture", 0) == 0) continue;
      // A run directory's lock file names whichever process last held it: not the run's data.
      if (e.path().filename() == "run.lock") continue;
      s[rel] = e.is_regular_file() ? slurp(e.path()) : "(directory)";
    }
    return s;
  }

  static Outcome run_row(const Row& row, std::size_t index) {
    char number[16];
    std::snprintf(number, sizeof number, "%03zu", index);
    const std::string rowrel = std::string("rows/") + number;
    const fs::path rowdir = dir_ / rowrel;
    fs::remove_all(rowdir);
    fs::create_directories(rowdir);
    std::vector<std::string> inputs;
    if (row.args.find("{CFG}") != std::string::npos) {
      spit(rowdir / "config.ini", row.ini);
      inputs.push_back("config.ini");
    }
    for (const auto& [name, text] : row.files) {
      spit(rowdir / name, text);
      inputs.push_back(name);
    }
    std::string args = row.args;
    replace_all(args, "{OUT}", rowrel + "/out");
    replace_all(args, "{CFG}", rowrel + "/config.ini");
    const std::string program = row.command.rfind("shearcell-analyze", 0) == 0 ? "shearcell-analyze" : "shearcell";
    fs::create_directories(dir_ / "capture");
    const std::string out = "capture/" + std::string(number) + ".out", err = "capture/" + std::string(number) + ".err";
    const std::string cmd = "cd " + dir_.string() + " && SHEARCELL_NO_FSYNC=1 timeout -k 5 300 " + bin(program) + " " +
                            args + " > " + out + " 2> " + err;
    const int raw = std::system(cmd.c_str());
    Outcome o;
    o.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    o.out = slurp(dir_ / out);
    o.err = slurp(dir_ / err);
    // What the table shows: the row's own paths without their directory.
    o.input = program + (args.empty() ? "" : " " + args);
    for (std::string* s : {&o.input, &o.err}) {
      replace_all(*s, dir_.string() + "/", "");
      replace_all(*s, rowrel + "/", "");
    }
    for (const auto& e : fs::recursive_directory_iterator(rowdir)) {
      const std::string rel = fs::relative(e.path(), rowdir).string();
      if (!e.is_directory() && std::find(inputs.begin(), inputs.end(), rel) == inputs.end()) o.left.push_back(rel);
    }
    return o;
  }

  // Runs every row of `command` and checks what every bad input must satisfy.
  static void check(const std::string& command) {
    const std::vector<Row> rows = all_rows();
    const auto before = fixture_state();
    int n = 0;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const Row& row = rows[i];
      if (row.command != command) continue;
      ++n;
      const Outcome o = run_row(row, i);
      SCOPED_TRACE(o.input + (row.ini.empty() ? "" : "  [config.ini: " + row.ini + "]"));
      EXPECT_EQ(o.status, row.status) << o.err;
      EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
      EXPECT_FALSE(o.err.empty() || o.err.back() != '\n') << o.err;
      EXPECT_EQ(o.err.rfind(row.command.substr(0, row.command.find(' ')) + ": ", 0), 0u) << o.err;
      EXPECT_NE(o.err.find(row.fragment), std::string::npos) << "expected '" << row.fragment << "' in: " << o.err;
      for (const char* noise :
           {"HDF5-DIAG", "terminate called", "Sanitizer", "runtime error", "#000", "internal error"})
        EXPECT_EQ(o.err.find(noise), std::string::npos) << o.err;
      EXPECT_TRUE(o.out.empty()) << "stdout: " << o.out;
      EXPECT_TRUE(o.left.empty()) << "left behind: " << ::testing::PrintToString(o.left);
    }
    EXPECT_GT(n, 0) << "no rows for " << command;
    EXPECT_TRUE(fixture_state() == before) << "a bad call changed an input file";
  }

  // The Markdown tables of docs/bad-input.md, from the programs' actual answers.
  static std::string markdown_table() {
    const std::vector<Row> rows = all_rows();
    std::vector<std::string> commands;  // one table each, in the order of their first row
    for (const Row& row : rows)
      if (std::find(commands.begin(), commands.end(), row.command) == commands.end()) commands.push_back(row.command);
    std::ostringstream md;
    for (const std::string& command : commands) {
      md << (command == commands.front() ? "" : "\n") << "**`" << command
         << "`**\n\n| input | exit | message (stderr) |\n|---|---|---|\n";
      for (std::size_t i = 0; i < rows.size(); ++i) {
        const Row& row = rows[i];
        if (row.command != command) continue;
        const Outcome o = run_row(row, i);
        std::string input = cell(o.input);
        if (!row.ini.empty()) input += " with `config.ini` = " + cell(row.ini.substr(0, row.ini.size() - 1));
        for (const auto& [name, text] : row.files)
          input += ", `" + name + "` = " + cell(text.substr(0, text.size() - 1));
        std::string err = o.err;
        if (!err.empty() && err.back() == '\n') err.pop_back();
        md << "| " << input << " | " << o.status << " | " << cell(err) << " |\n";
      }
    }
    return md.str();
  }

  static inline fs::path dir_;
};

class BadInputDocs : public BadInput {};

// docs/bad-input.md carries the generated tables between two markers. To regenerate them after
// changing a row or a message: SHEARCELL_UPDATE_DOCS=1 test_bad_input --gtest_filter=BadInputDocs.*
TEST_F(BadInputDocs, TableMatchesPrograms) {
  const fs::path doc = fs::path(SHEARCELL_SOURCE_DIR) / "docs" / "bad-input.md";
  const std::string s = slurp(doc);
  ASSERT_FALSE(s.empty()) << "cannot read " << doc;
  const std::string begin = "<!-- bad-input:begin -->\n", end = "<!-- bad-input:end -->";
  const auto b = s.find(begin), e = s.find(end);
  ASSERT_TRUE(b != std::string::npos && e != std::string::npos && b < e) << "markers missing in " << doc;
  const std::string table = markdown_table();
  const std::string documented = s.substr(b + begin.size(), e - b - begin.size());
  if (std::getenv("SHEARCELL_UPDATE_DOCS") && documented != table) {
    std::ofstream(doc) << s.substr(0, b + begin.size()) << table << s.substr(e);
    GTEST_SKIP() << "rewrote the bad-input tables in " << doc;
  }
  EXPECT_EQ(documented, table) << "regenerate: SHEARCELL_UPDATE_DOCS=1 test_bad_input --gtest_filter=BadInputDocs.*";
}

TEST_F(BadInput, Shearcell) { check("shearcell"); }
TEST_F(BadInput, ShearcellRun) { check("shearcell run"); }
TEST_F(BadInput, ShearcellRunConfiguration) { check("shearcell run: configuration"); }
TEST_F(BadInput, ShearcellResume) { check("shearcell resume"); }
TEST_F(BadInput, ShearcellInfo) { check("shearcell info"); }
TEST_F(BadInput, ShearcellWatch) { check("shearcell watch"); }
TEST_F(BadInput, ShearcellKeys) { check("shearcell keys"); }
TEST_F(BadInput, ShearcellConfig) { check("shearcell config"); }
TEST_F(BadInput, Analyze) { check("shearcell-analyze"); }
TEST_F(BadInput, AnalyzeStress) { check("shearcell-analyze stress"); }
TEST_F(BadInput, AnalyzeNfit) { check("shearcell-analyze nfit"); }
TEST_F(BadInput, AnalyzeWidths) { check("shearcell-analyze widths"); }
TEST_F(BadInput, AnalyzeCorr) { check("shearcell-analyze corr"); }
TEST_F(BadInput, AnalyzeEnergy) { check("shearcell-analyze energy"); }
TEST_F(BadInput, AnalyzeProfiles) { check("shearcell-analyze profiles"); }
TEST_F(BadInput, AnalyzeFit) { check("shearcell-analyze fit"); }
TEST_F(BadInput, AnalyzeExport) { check("shearcell-analyze export"); }

TEST(BadInputRows, EveryRowBelongsToATest) {
  const std::vector<std::string> tested = {"shearcell",
                                           "shearcell run",
                                           "shearcell run: configuration",
                                           "shearcell resume",
                                           "shearcell info",
                                           "shearcell watch",
                                           "shearcell keys",
                                           "shearcell config",
                                           "shearcell-analyze",
                                           "shearcell-analyze stress",
                                           "shearcell-analyze nfit",
                                           "shearcell-analyze widths",
                                           "shearcell-analyze corr",
                                           "shearcell-analyze energy",
                                           "shearcell-analyze profiles",
                                           "shearcell-analyze fit",
                                           "shearcell-analyze export"};
  for (const Row& r : all_rows())
    EXPECT_NE(std::find(tested.begin(), tested.end(), r.command), tested.end()) << r.command << ": " << r.args;
}

// A file the program may not read. chmod 000 does not stop root, so as root this cannot be
// staged (the directory-in-place-of-a-file rows above cover an input that cannot be read).
TEST_F(BadInput, UnreadableFiles) {
  if (::geteuid() == 0) GTEST_SKIP() << "running as root: chmod 000 does not stop root from reading a file";
  const fs::path locked = dir_ / "locked";
  fs::create_directories(locked);
  fs::copy_file(dir_ / "run/run.h5", locked / "run.h5");
  spit(locked / "config.ini", "[run]\nseed = 1\n");
  fs::permissions(locked / "run.h5", fs::perms::none);
  fs::permissions(locked / "config.ini", fs::perms::none);
  const std::vector<Row> rows = {
      {"shearcell", "run locked/config.ini --out {OUT}", 4, "locked/config.ini: Permission denied"},
      {"shearcell", "run {CFG} --out {OUT}", 4, "locked/config.ini: Permission denied",
       "include = ../../locked/config.ini\n"},
      {"shearcell", "info locked/run.h5", 4, "locked/run.h5: cannot open (Permission denied)"},
      {"shearcell", "resume locked", 4, "locked/run.h5: cannot open (Permission denied)"},
      {"shearcell-analyze", "stress locked/run.h5 --out {OUT}.h5", 2, "locked/run.h5: cannot open (Permission denied)"},
      {"shearcell-analyze", "energy locked/run.h5 --out {OUT}.h5", 2, "locked/run.h5: cannot open (Permission denied)"},
      {"shearcell-analyze", "fit bagnold run/run.h5 locked/run.h5 --out {OUT}.h5", 2,
       "locked/run.h5: cannot open (Permission denied)"},
      {"shearcell-analyze", "export locked/run.h5 --out {OUT}.csv", 2,
       "locked/run.h5: cannot open (Permission denied)"},
  };
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Outcome o = run_row(rows[i], 900 + i);
    SCOPED_TRACE(o.input);
    EXPECT_EQ(o.status, rows[i].status) << o.err;
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
    EXPECT_NE(o.err.find(rows[i].fragment), std::string::npos) << o.err;
    EXPECT_EQ(o.err.find("HDF5"), std::string::npos) << o.err;
    EXPECT_TRUE(o.out.empty()) << o.out;
    EXPECT_TRUE(o.left.empty()) << ::testing::PrintToString(o.left);
  }
  fs::permissions(locked / "run.h5", fs::perms::owner_all);
  fs::permissions(locked / "config.ini", fs::perms::owner_all);
}

// A run file where a checkpoint belongs is not a bad input but damage the resume repairs: it
// skips that checkpoint, says so, and goes on from the newest valid one.
TEST_F(BadInput, ResumeSkipsARunFileAmongTheCheckpoints) {
  const fs::path d = dir_ / "runasckpt";
  fs::copy(dir_ / "run", d, fs::copy_options::recursive);
  fs::copy_file(d / "run.h5", d / "checkpoints" / "ckpt-999999.h5");
  const std::string cmd = "cd " + dir_.string() + " && SHEARCELL_NO_FSYNC=1 " + bin("shearcell") +
                          " resume runasckpt --until 0.07 > capture-runasckpt.out 2> capture-runasckpt.err";
  const int raw = std::system(cmd.c_str());
  const std::string err = slurp(dir_ / "capture-runasckpt.err");
  EXPECT_EQ(WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, 0) << err;
  EXPECT_NE(err.find("skipped checkpoint ckpt-999999.h5"), std::string::npos) << err;
  EXPECT_NE(err.find("not a shearcell checkpoint"), std::string::npos) << err;
  EXPECT_NE(err.find("resuming from"), std::string::npos) << err;
  EXPECT_EQ(err.find("starting again"), std::string::npos) << err;
}

}  // namespace
}  // namespace shearcell
