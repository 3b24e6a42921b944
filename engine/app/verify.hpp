#pragma once
// `shearcell verify DIR`: reads a whole run — every chunk of the run file against its checksum,
// every checkpoint against its own, the flush journal — and says in one line whether it is whole
// (docs/reliability.md). Read-only: it may be run on a live run.
#include <filesystem>
#include <iosfwd>
#include <string>

namespace shearcell {

struct Verdict {
  bool ok = false;
  std::string line;  // "DIR: ok: ..." or "DIR: damaged: ..."
};

Verdict verify_run(const std::filesystem::path& dir);

// Prints the verdict; exit status 0 whole, 4 damaged.
int command_verify(const std::string& dir, std::ostream& out);

}  // namespace shearcell
