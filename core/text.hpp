#pragma once
// Text from users and files as it appears in a one-line error message. Nothing invisible or
// line-breaking gets through, and nothing long: a 100 MB value or a binary file's bytes are cut.
//  * control bytes (< 0x20, 0x7f) and bytes that are not valid UTF-8 (truncated sequences,
//    overlong forms, surrogates, > U+10FFFF) as \xHH; the byte-order mark U+FEFF as
//    \xEF\xBB\xBF (how editors and hex dumps name it);
//  * every other non-ASCII character as <U+XXXX>, e.g. a no-break space as <U+00A0>: a
//    message never depends on the terminal's encoding, and the brackets keep "0.4<U+00A0>0"
//    readable where the code point touches digits.
// And numbers as text meant to be read back (shortest_text).
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <string>
#include <string_view>

namespace shearcell {

namespace text_detail {

// The valid UTF-8 sequence starting at s[i]: its length (2 to 4) and code point; 0 if there is
// none (RFC 3629: shortest form only, no surrogates, at most U+10FFFF).
inline std::size_t utf8_sequence(std::string_view s, std::size_t i, char32_t& cp) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char b0 = byte(i);
  std::size_t n = 0;
  unsigned char lo = 0x80, hi = 0xBF;  // the allowed range of the second byte
  if (b0 >= 0xC2 && b0 <= 0xDF) {
    n = 2;
  } else if (b0 >= 0xE0 && b0 <= 0xEF) {
    n = 3;
    if (b0 == 0xE0) lo = 0xA0;  // overlong below U+0800
    if (b0 == 0xED) hi = 0x9F;  // surrogates U+D800..U+DFFF
  } else if (b0 >= 0xF0 && b0 <= 0xF4) {
    n = 4;
    if (b0 == 0xF0) lo = 0x90;  // overlong below U+10000
    if (b0 == 0xF4) hi = 0x8F;  // above U+10FFFF
  } else {
    return 0;
  }
  if (i + n > s.size() || byte(i + 1) < lo || byte(i + 1) > hi) return 0;
  char32_t c = b0 & (0x7F >> n);
  for (std::size_t k = 1; k < n; ++k) {
    if ((byte(i + k) & 0xC0) != 0x80) return 0;
    c = (c << 6) | (byte(i + k) & 0x3F);
  }
  cp = c;
  return n;
}

// Appends the character at s[i] as shown and returns the bytes it took.
inline std::size_t append_escaped(std::string& out, std::string_view s, std::size_t i) {
  char buf[16];
  const unsigned char b = static_cast<unsigned char>(s[i]);
  if (b >= 0x20 && b < 0x7F) {
    out += static_cast<char>(b);
    return 1;
  }
  char32_t cp = 0;
  const std::size_t n = b >= 0x80 ? utf8_sequence(s, i, cp) : 0;
  if (n == 0) {
    std::snprintf(buf, sizeof buf, "\\x%02X", static_cast<unsigned>(b));
    out += buf;
    return 1;
  }
  if (cp == 0xFEFF) {
    out += "\\xEF\\xBB\\xBF";
  } else {
    std::snprintf(buf, sizeof buf, "<U+%04X>", static_cast<unsigned>(cp));
    out += buf;
  }
  return n;
}

// s escaped, cut before the first character that would take it beyond `limit` characters; a
// cut one ends in "... (N bytes)", N the length of all of s.
inline std::string escaped(std::string_view s, std::size_t limit) {
  std::string out;
  std::string piece;
  for (std::size_t i = 0; i < s.size();) {
    piece.clear();
    const std::size_t n = append_escaped(piece, s, i);
    if (out.size() + piece.size() > limit) return out + "... (" + std::to_string(s.size()) + " bytes)";
    out += piece;
    i += n;
  }
  return out;
}

}  // namespace text_detail

// A user's value (or file name) in a message: escaped as above, at most 60 characters of it
// (about 80 with the note of the full length), '' when empty.
inline std::string shown(std::string_view value) { return value.empty() ? "''" : text_detail::escaped(value, 60); }

// The same between single quotes, for messages that quote the value: '' when empty.
inline std::string shown_quoted(std::string_view value) {
  std::string s(1, '\'');
  s += text_detail::escaped(value, 60);
  return s += '\'';
}

// What a program's top-level error printer writes: the whole message escaped as above (no
// newline survives) and cut at 500 characters: a last guard for text that did not go through
// shown(), such as a library's message with a file name in it (long enough for a message that
// names a run directory and its checkpoints).
inline std::string one_line(std::string_view message) { return text_detail::escaped(message, 500); }

// A double as the shortest decimal that reads back (strtod, std::from_chars) to the same bits:
// 0.0027, not %.17g's 0.0027000000000000001. An integer below 2^53 in magnitude prints as an
// integer (1000000, not 1e+06; -0 keeps its sign), as %.17g did; from 2^53 on always with an
// exponent (1.2345678901234567e+20, not 123456789012345670000, which a reader of integers would
// take for another number); nan, inf and -inf as printf writes them. Every number the programs
// print to be read back (CSV, JSON, the export formats, messages with a time) goes through here;
// the resolved configuration and the scene id keep their own (engine/scene/config.cpp, scene.cpp:
// what they write is hashed and stored).
inline std::string shortest_text(double x) {
  char buf[32];  // the longest shortest form, -2.2250738585072014e-308, is 24 characters
  const double a = std::abs(x);
  const auto r = a < 0x1p53 && x == std::trunc(x) ? std::to_chars(buf, buf + sizeof buf, x, std::chars_format::fixed)
                 : a >= 0x1p53 ? std::to_chars(buf, buf + sizeof buf, x, std::chars_format::scientific)
                               : std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

}  // namespace shearcell
