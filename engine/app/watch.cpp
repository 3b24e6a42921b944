// `shearcell watch DIR`: a run's progress, from outside it (docs/run-status.md, "shearcell watch").
// Every refresh reads the run file as `info` does (a reader of a live file opens it under
// the writer's commit lock and sees its last committed flush, i.e. its newest checkpoint), the
// last line of DIR/run.log and whether a process holds DIR/run.lock; it writes nothing.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include "checkpoints/run_file.hpp"
#include "engine/app/commands.hpp"
#include "engine/app/run_lock.hpp"
#include "core/error.hpp"

namespace fs = std::filesystem;

namespace shearcell {

namespace {

// The last non-empty line of `file` without its time stamp (run.log lines start "TIME shearcell: ").
std::string last_log_line(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return {};
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  const std::streamoff from = size > 4096 ? size - 4096 : 0;
  in.seekg(from);
  std::string tail((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  while (!tail.empty() && (tail.back() == '\n' || tail.back() == '\r')) tail.pop_back();
  const auto nl = tail.rfind('\n');
  std::string line = nl == std::string::npos ? tail : tail.substr(nl + 1);
  const auto sp = line.find(' ');
  if (sp != std::string::npos && line.starts_with("20")) line.erase(0, sp + 1);
  if (line.starts_with("shearcell: ")) line.erase(0, 11);
  return line;
}

std::string fmt(const char* f, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, x);
  return buf;
}

// One refresh: what the run file's last committed flush holds, and the run's own last status.
std::string watch_line(const fs::path& dir, long holder) {
  std::ostringstream m;
  m << (holder != 0 ? "running" : "not running");
  if (holder > 0) m << " (pid " << holder << ")";
  std::error_code ec;
  const fs::path file = dir / "run.h5";
  if (!fs::exists(file, ec)) {
    m << (fs::exists(dir / "run.h5.part", ec) ? ": starting (no checkpoint yet)" : ": no run.h5 yet");
  } else {
    const RunFileReader reader(file);
    const RunHeader& h = reader.header();
    m << ": committed t = " << fmt("%.6g", h.t_end) << " s";
    const std::vector<SeriesRow> series = reader.series();
    if (!series.empty()) {
      const SeriesRow& r = series.back();
      m << ", series t = " << fmt("%.6g", r.t) << " s E* = " << fmt("%.4g", r.scaled_energy) << " events "
        << r.events << " collisions " << r.collisions_pp + r.collisions_wall;
      if (h.geometry == "couette") m << " y_b " << fmt("%.4g", r.yb);
    }
    m << ", wall log " << reader.lengths().walls << " rows";
  }
  const std::string status = last_log_line(dir / "run.log");
  if (!status.empty()) m << "; last status: " << status;
  return m.str();
}

}  // namespace

int command_watch(const std::string& path, double interval, std::ostream& out) {
  if (!(interval > 0.0) || interval > 3600.0)
    throw InputError("--interval " + fmt("%g", interval) + ": must be > 0 and <= 3600 s");
  fs::path dir(path);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    if (dir.filename() == "run.h5") dir = dir.parent_path();
    if (dir.empty()) dir = ".";
    if (!fs::is_directory(dir, ec)) throw FileError(path + ": no such run directory");
  }
  const bool tty = &out == &std::cout && isatty(STDOUT_FILENO);
  while (true) {
    const long holder = RunLock::holder(dir);
    const std::string line = watch_line(dir, holder);
    if (tty)
      out << "\r\033[K" << line << std::flush;
    else
      out << line << std::endl;
    if (holder == 0) {
      if (tty) out << "\n";
      return 0;
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(interval));
  }
}

}  // namespace shearcell
