// Error lines stay one short line (issue 26): shown() and one_line() (engine/core/text.hpp) make
// any value printable ASCII, with the bad bytes visible as escapes, and cut it short.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>

#include "engine/core/text.hpp"

using namespace shearcell;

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
  EXPECT_LE(l.size(), 330u);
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

}  // namespace
