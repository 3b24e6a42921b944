#pragma once
// shearcell-analyze: the subcommands of docs/analysis.md on top of the numeric core. The executable's
// main() only calls analyze_main; everything else lives here so it is built and tested with
// the library. Exit status: 0 success; 2 bad input (command line, missing/foreign/truncated run
// file, wrong format version, empty range, impossible sensors, dt <= 0); 4 the result could not
// be written; 1 internal error. Every error is one line on stderr.
#include <iosfwd>
#include <string>
#include <vector>

namespace shearcell::analysis {

int analyze_main(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

// The --help text.
const char* analyze_usage();

}  // namespace shearcell::analysis
