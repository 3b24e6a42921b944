// Error lines stay one short line (issue 26): a user's value or file name is echoed through
// shown() (core/text.hpp) and every top-level error printer applies one_line(). A 100 MB
// value, a binary file's bytes, a byte-order mark or a no-break space end as at most ~400
// printable ASCII characters, with the bad bytes visible as escapes.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/analyze_commands.hpp"
#include "core/text.hpp"
#include "support/programs.hpp"

using namespace shearcell;
namespace fs = std::filesystem;

namespace {

// ------------------------------------------------------------------------ shown, one_line

TEST(Shown, PrintableAsciiIsUnchangedAndEmptyIsQuoted) {
  EXPECT_EQ(shown("run.duration = 1 s"), "run.duration = 1 s");
  EXPECT_EQ(shown("<d> [a] 'b' \\ ~"), "<d> [a] 'b' \\ ~");
  EXPECT_EQ(shown(""), "''");
  EXPECT_EQ(shown_quoted(""), "''");
  EXPECT_EQ(shown_quoted("abc"), "'abc'");
}

TEST(Shown, ControlBytesAsHex) {
  EXPECT_EQ(shown(std::string("a\nb\tc\rd\x7f"
                              "e\x01",
                              10)),
            "a\\x0Ab\\x09c\\x0Dd\\x7Fe\\x01");
  EXPECT_EQ(shown(std::string("\0x", 2)), "\\x00x");
}

TEST(Shown, NonAsciiCodePointsAsUPlus) {
  EXPECT_EQ(shown("0.4\xC2\xA0"
                  "0"),
            "0.4<U+00A0>0");                 // no-break space inside a number
  EXPECT_EQ(shown("\xCF\x83"), "<U+03C3>");  // sigma
  EXPECT_EQ(shown("\xE2\x9F\xA8"
                  "d\xE2\x9F\xA9"),
            "<U+27E8>d<U+27E9>");
  EXPECT_EQ(shown("\xF0\x9F\x98\x80"), "<U+1F600>");
  EXPECT_EQ(shown("\xF4\x8F\xBF\xBF"), "<U+10FFFF>");  // the largest code point
  EXPECT_EQ(shown("\xED\x9F\xBF"), "<U+D7FF>");        // just below the surrogates
  EXPECT_EQ(shown("\xEE\x80\x80"), "<U+E000>");        // just above them
  EXPECT_EQ(shown("\xC2\x80"), "<U+0080>");            // the smallest two-byte form
}

TEST(Shown, ByteOrderMarkAsItsBytes) {
  EXPECT_EQ(shown("\xEF\xBB\xBF[run]"), "\\xEF\\xBB\\xBF[run]");
  EXPECT_EQ(shown("a\xEF\xBB\xBF"), "a\\xEF\\xBB\\xBF");
}

TEST(Shown, InvalidUtf8ByteByByte) {
  EXPECT_EQ(shown("\x80"), "\\x80");             // a lone continuation byte
  EXPECT_EQ(shown("\xE2\x82"), "\\xE2\\x82");    // truncated at the end
  EXPECT_EQ(shown("\xE2\x82x"), "\\xE2\\x82x");  // truncated before ASCII
  EXPECT_EQ(shown("\xF0\x9F\x98"), "\\xF0\\x9F\\x98");
  EXPECT_EQ(shown("\xC3\xC3\xA9"), "\\xC3<U+00E9>");  // a new lead byte restarts
  EXPECT_EQ(shown("\xC0\xAF"), "\\xC0\\xAF");         // overlong '/'
  EXPECT_EQ(shown("\xC1\xBF"), "\\xC1\\xBF");
  EXPECT_EQ(shown("\xE0\x80\xAF"), "\\xE0\\x80\\xAF");           // overlong, three bytes
  EXPECT_EQ(shown("\xF0\x80\x80\xAF"), "\\xF0\\x80\\x80\\xAF");  // overlong, four bytes
  EXPECT_EQ(shown("\xED\xA0\x80"), "\\xED\\xA0\\x80");           // surrogate U+D800
  EXPECT_EQ(shown("\xED\xBF\xBF"), "\\xED\\xBF\\xBF");           // surrogate U+DFFF
  EXPECT_EQ(shown("\xF4\x90\x80\x80"), "\\xF4\\x90\\x80\\x80");  // above U+10FFFF
  EXPECT_EQ(shown("\xF5\x80\x80\x80"), "\\xF5\\x80\\x80\\x80");
  EXPECT_EQ(shown("\xFE\xFF"), "\\xFE\\xFF");
}

TEST(Shown, LongValuesAreCutWithTheirLength) {
  const std::string big = "0.4" + std::string(100 * 1024 * 1024, '0');
  const std::string s = shown(big);
  EXPECT_LE(s.size(), 90u) << s;
  EXPECT_EQ(s.rfind("0.4000", 0), 0u) << s;
  EXPECT_NE(s.find("... (104857603 bytes)"), std::string::npos) << s;
  // The cut never splits an escape.
  const std::string c = shown(std::string(1000, '\x01'));
  const std::string head = c.substr(0, c.find("..."));
  EXPECT_EQ(head.size() % 4, 0u) << c;
  EXPECT_NE(c.find("... (1000 bytes)"), std::string::npos) << c;
  const std::string u = shown(std::string(1000, 'a') + "\xC2\xA0");
  EXPECT_EQ(u.find("<U+"), std::string::npos) << u;
  // A value that fits is not cut.
  EXPECT_EQ(shown(std::string(60, 'x')), std::string(60, 'x'));
}

bool printable_ascii(const std::string& s) {
  return std::all_of(s.begin(), s.end(), [](char ch) { return ch >= 0x20 && ch < 0x7f; });
}

TEST(OneLine, NothingInvisibleAndNothingLong) {
  EXPECT_EQ(one_line("a: b\nc"), "a: b\\x0Ac");
  const std::string long_message = "x: " + std::string(5000, 'y') + "\n";
  const std::string l = one_line(long_message);
  EXPECT_LE(l.size(), 530u);  // 500 characters and the note of the length
  EXPECT_NE(l.find("(5004 bytes)"), std::string::npos) << l;
  // Messages made of shown() values pass unchanged.
  const std::string m = "cell.nu = " +
                        shown(
                            "0.4\xC2\xA0"
                            "0") +
                        ": must be a finite number";
  EXPECT_EQ(one_line(m), m);
}

// Random bytes (a fixed seed) always come out printable, short, and the same when shown again.
TEST(Shown, AnyBytesComeOutPrintableAscii) {
  std::mt19937 rng(26);
  for (int i = 0; i < 2000; ++i) {
    std::string s(rng() % 200, '\0');
    for (char& ch : s) ch = static_cast<char>(rng() % 256);
    const std::string v = shown(s), l = one_line(s);
    ASSERT_TRUE(printable_ascii(v)) << v;
    ASSERT_TRUE(printable_ascii(l)) << l;
    ASSERT_LE(v.size(), 90u) << v;
    ASSERT_EQ(one_line(v), v);
  }
}

// --------------------------------------------------------------------------- the programs

struct Call {
  int status = -1;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

void spit(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

// The program with these arguments, exactly (no shell: newlines and any byte pass through).
Call run_argv(const fs::path& dir, std::vector<std::string> argv) {
  const fs::path out = dir / "call.out", err = dir / "call.err";
  std::vector<char*> a;
  for (std::string& s : argv) a.push_back(s.data());
  a.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::chdir(dir.c_str()) != 0) ::_exit(126);
    const int fo = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int fe = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fo, 1);
    ::dup2(fe, 2);
    ::setenv("SHEARCELL_NO_FSYNC", "1", 1);
    ::execv(a[0], a.data());
    ::_exit(127);
  }
  int st = 0;
  ::waitpid(pid, &st, 0);
  Call c;
  c.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  c.out = slurp(out);
  c.err = slurp(err);
  return c;
}

// Exit `status`, one line on stderr of at most 400 printable ASCII characters starting with the
// program's name, holding every fragment; nothing on stdout.
void expect_one_short_line(const std::string& err, const std::string& out, int got, int status,
                           const std::string& program, const std::vector<std::string>& fragments) {
  EXPECT_EQ(got, status) << err.substr(0, 1000);
  ASSERT_FALSE(err.empty());
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err.substr(0, 1000);
  EXPECT_EQ(err.back(), '\n');
  const std::string line = err.substr(0, err.size() - 1);
  EXPECT_LE(line.size(), 400u) << line.substr(0, 1000);
  EXPECT_TRUE(printable_ascii(line)) << line.substr(0, 1000);
  EXPECT_EQ(line.rfind(program + ": ", 0), 0u) << line.substr(0, 1000);
  for (const std::string& f : fragments)
    EXPECT_NE(line.find(f), std::string::npos) << "expected '" << f << "' in: " << line;
  EXPECT_TRUE(out.empty()) << out.substr(0, 1000);
}

void expect_one_short_line(const Call& c, int status, const std::string& program,
                           const std::vector<std::string>& fragments) {
  expect_one_short_line(c.err, c.out, c.status, status, program, fragments);
}

class ErrorLines : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = shearcell::testing::scratch_path("error_lines", "fixture");
    fs::create_directories(dir_);
    spit(dir_ / "empty.ini", "");
    // A short run for the analyzer's option values (T_w short enough for the default dt).
    const Call r = run({shearcell(), "run", "empty.ini", "--set", "run.duration=0.02", "--set",
                        "bottom.angular_frequency=2300", "--out", "R"});
    ASSERT_EQ(r.status, 0) << r.err;
  }
  static std::string shearcell() { return shearcell::testing::shearcell_bin(); }
  static std::string analyze() { return std::string(SHEARCELL_BIN_DIR) + "/shearcell-analyze"; }
  static Call run(const std::vector<std::string>& argv) { return run_argv(dir_, argv); }
  static Call run_config(const std::string& name, const std::string& text) {
    spit(dir_ / name, text);
    return run({shearcell(), "run", name, "--out", "out"});
  }
  static inline fs::path dir_;
};

TEST_F(ErrorLines, AConfigurationValueOf100MB) {
  const std::string value = "0.4" + std::string(100 * 1024 * 1024, '0') + "x";
  const Call c = run_config("big.ini", "[cell]\nnu = " + value + "\n");
  expect_one_short_line(c, 2, "shearcell",
                        {"cell.nu = 0.4000", "... (" + std::to_string(value.size()) + " bytes)", "[big.ini]"});
  fs::remove(dir_ / "big.ini");
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(ErrorLines, LongSetValuesAndKeys) {
  const std::string v(100000, '7');
  expect_one_short_line(run({shearcell(), "run", "empty.ini", "--set", "cell.nu=" + v, "--out", "out"}), 2, "shearcell",
                        {"cell.nu = 7777", "(100000 bytes)", "[--set]"});
  expect_one_short_line(run({shearcell(), "run", "empty.ini", "--set", "cell." + v + "=1", "--out", "out"}), 2,
                        "shearcell", {"unknown key cell.7777", "keys of [cell]"});
  expect_one_short_line(run({shearcell(), "run", "empty.ini", "--set", v, "--out", "out"}), 2, "shearcell",
                        {"--set 7777", "expected section.key=value"});
  expect_one_short_line(run({shearcell(), "run", "empty.ini", "--out", "out", "--until", v + "x"}), 2, "shearcell",
                        {"--until = '7777", "not a time"});
  expect_one_short_line(run({shearcell(), "run", "empty.ini", "--out", "out", "--" + v}), 2, "shearcell",
                        {"unknown option --7777", "(100000 bytes)"});
  expect_one_short_line(run({shearcell(), v}), 2, "shearcell", {"unknown command '7777", "(commands: run"});
}

TEST_F(ErrorLines, BinaryFilesAsConfiguration) {
  std::mt19937 rng(26);
  std::string any(4096, '\0'), high(4096, '\0');
  for (char& ch : any) ch = static_cast<char>(rng() % 256);
  for (char& ch : high) ch = static_cast<char>(0x80 + rng() % 128);  // no control byte, no newline
  expect_one_short_line(run_config("any.bin", any), 2, "shearcell", {"any.bin:", "not a text file"});
  expect_one_short_line(run_config("high.bin", high), 2, "shearcell",
                        {"high.bin:1: malformed line '", "\\x", "(4096 bytes)'"});
  expect_one_short_line(run({shearcell(), "run", "R/run.h5", "--out", "out"}), 2, "shearcell",
                        {"R/run.h5:", "not a text file"});
}

TEST_F(ErrorLines, AByteOrderMarkIsRefusedAndNamed) {
  expect_one_short_line(run_config("bom.ini", "\xEF\xBB\xBF[cell]\nnu = 0.4\n"), 2, "shearcell",
                        {"bom.ini:1: starts with a UTF-8 byte-order mark (\\xEF\\xBB\\xBF)"});
  spit(dir_ / "bom-inc.ini", "\xEF\xBB\xBF# included\n");
  expect_one_short_line(run_config("top.ini", "include = bom-inc.ini\n"), 2, "shearcell",
                        {"bom-inc.ini:1: starts with a UTF-8 byte-order mark"});
  // Elsewhere a BOM is an invisible character like any other: shown.
  expect_one_short_line(run_config("mid.ini", "[cell]\nnu = 0.4\xEF\xBB\xBF\n"), 2, "shearcell",
                        {"cell.nu = 0.4\\xEF\\xBB\\xBF"});
}

TEST_F(ErrorLines, ANoBreakSpaceIsVisible) {
  expect_one_short_line(run_config("nbsp.ini",
                                   "[cell]\nnu = 0.4\xC2\xA0"
                                   "0\n"),
                        2, "shearcell", {"cell.nu = 0.4<U+00A0>0: must be a finite number"});
  expect_one_short_line(run_config("nbsp-key.ini", "[cell]\nnu\xC2\xA0= 0.4\n"), 2, "shearcell",
                        {"unknown key cell.nu<U+00A0>"});
  expect_one_short_line(run_config("nbsp-section.ini", "[cell\xC2\xA0]\nnu = 0.4\n"), 2, "shearcell",
                        {"unknown section [cell<U+00A0>]"});
  expect_one_short_line(run({analyze(), "stress", "R/run.h5", "--sensors", "square:1\xC2\xA0", "--out", "x.h5"}), 2,
                        "shearcell-analyze", {"--sensors = 'square:1<U+00A0>'"});
}

// 1 MB does not fit in one argument of a program (Linux: 128 KiB), so it goes to analyze_main
// in the process; 100 kB go through the program.
TEST_F(ErrorLines, AnAnalyzerOptionOf1MB) {
  const std::string v(1 << 20, '9');
  const std::string run_file = (dir_ / "R/run.h5").string();
  const std::string x = (dir_ / "x.h5").string();
  const std::vector<std::pair<std::vector<std::string>, int>> calls = {
      {{"stress", run_file, "--sensors", v, "--out", x}, 2},
      {{"stress", run_file, "--bins", v, "--out", x}, 2},
      {{"widths", run_file, "--sectors", v, "--out", x}, 2},
      {{"widths", run_file, "--dts", "1," + v + "Tw", "--out", x}, 2},
      {{"stress", run_file, "--" + v, "1", "--out", x}, 2},
      {{"fit", v, run_file}, 2},
      {{v}, 2},
      {{"energy", run_file, "--out", v}, 4},  // a file name too long to create
  };
  for (const auto& [args, expected] : calls) {
    std::ostringstream out, err;
    const int status = analysis::analyze_main(args, out, err);
    SCOPED_TRACE(args.front().substr(0, 20) + " " + (args.size() > 2 ? args[2].substr(0, 20) : ""));
    expect_one_short_line(err.str(), out.str(), status, expected, "shearcell-analyze", {"9999"});
  }
  EXPECT_FALSE(fs::exists(dir_ / "x.h5"));
  const std::string w(100000, '9');
  expect_one_short_line(run({analyze(), "stress", "R/run.h5", "--bins", w, "--out", "x.h5"}), 2, "shearcell-analyze",
                        {"--bins = '9999", "(100000 bytes)': not an integer"});
}

// Messages that do not go through shown() (the HDF5 layer names files as given) still come out
// as one line: one_line in each program's error printer.
TEST_F(ErrorLines, FileNamesWithNewlines) {
  spit(dir_ / "t\nx.h5", "not HDF5\n");
  expect_one_short_line(run({shearcell(), "info", "t\nx.h5"}), 4, "shearcell", {"t\\x0Ax.h5: not an HDF5 file"});
  expect_one_short_line(run({analyze(), "energy", "t\nx.h5", "--out", "e.h5"}), 2, "shearcell-analyze",
                        {"t\\x0Ax.h5: not an HDF5 file"});
  expect_one_short_line(run({shearcell(), "run", "no\nsuch.ini", "--out", "out"}), 4, "shearcell",
                        {"cannot read config file no\\x0Asuch.ini: no such file"});
  expect_one_short_line(run({analyze(), "energy", "R/run.h5", "--out", "a\nb/x.h5"}), 4, "shearcell-analyze",
                        {"a\\x0Ab/x.h5: cannot write the result: a\\x0Ab does not exist"});
  fs::remove(dir_ / "t\nx.h5");
}

// Our own words are ASCII, so escaping never garbles them: every string literal in the
// programs' sources (comments may use any character).
TEST(OwnMessages, EveryStringLiteralIsAscii) {
  std::vector<std::string> found;
  for (const char* folder : {"engine", "analysis", "checkpoints"})
    for (const auto& e : fs::recursive_directory_iterator(fs::path(SHEARCELL_SOURCE_DIR) / folder)) {
      const std::string ext = e.path().extension().string();
      if (ext != ".cpp" && ext != ".hpp") continue;
      const std::string s = slurp(e.path());
      enum { code, line_comment, block_comment, string_lit, char_lit, raw } state = code;
      std::string raw_end;
      int line = 1;
      for (std::size_t i = 0; i < s.size(); ++i) {
        const char ch = s[i];
        if (ch == '\n') ++line;
        switch (state) {
          case code:
            if (s.compare(i, 2, "//") == 0)
              state = line_comment;
            else if (s.compare(i, 2, "/*") == 0)
              state = block_comment;
            else if (ch == 'R' && i + 1 < s.size() && s[i + 1] == '"' &&
                     (i == 0 || !std::isalnum(static_cast<unsigned char>(s[i - 1])))) {
              const std::size_t open = s.find('(', i);
              raw_end = ")" + s.substr(i + 2, open - i - 2) + "\"";
              state = raw;
              i = open;
            } else if (ch == '"')
              state = string_lit;
            else if (ch == '\'' && !(i > 0 && std::isxdigit(static_cast<unsigned char>(s[i - 1]))))
              state = char_lit;
            break;
          case line_comment:
            if (ch == '\n') state = code;
            break;
          case block_comment:
            if (s.compare(i, 2, "*/") == 0) state = code, ++i;
            break;
          case string_lit:
          case char_lit:
            if (ch == '\\')
              ++i;
            else if (ch == (state == string_lit ? '"' : '\''))
              state = code;
            else if (static_cast<unsigned char>(ch) >= 0x80)
              found.push_back(e.path().string() + ":" + std::to_string(line));
            break;
          case raw:
            if (s.compare(i, raw_end.size(), raw_end) == 0)
              state = code, i += raw_end.size() - 1;
            else if (static_cast<unsigned char>(ch) >= 0x80)
              found.push_back(e.path().string() + ":" + std::to_string(line));
            break;
        }
      }
    }
  found.erase(std::unique(found.begin(), found.end()), found.end());
  EXPECT_TRUE(found.empty()) << ::testing::PrintToString(found);
}

}  // namespace
