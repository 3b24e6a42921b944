#pragma once
// What "shortest round-trip decimal" means, checked from outside the code that writes it
// (shortest_text, core/text.hpp): the text reads back to the same bits, and printf's correctly
// rounded %.{p}g with fewer significant digits does not.
#include <bit>
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

namespace shearcell::testing {

// The significant digits of a number's text: its mantissa's digits without the leading and
// trailing zeros ("0.00270" and "2.7e-03": 2; "1000000": 1; "0": 1).
inline int significant_digits(std::string_view s) {
  std::string d;
  for (const char c : s.substr(0, s.find_first_of("eE")))
    if (std::isdigit(static_cast<unsigned char>(c))) d += c;
  const auto first = d.find_first_not_of('0');
  if (first == std::string::npos) return 1;
  return static_cast<int>(d.find_last_not_of('0') - first + 1);
}

inline bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

// Empty if `text` is x's shortest round-trip decimal; else what is wrong with it.
inline std::string shortest_problem(double x, const std::string& text) {
  char* end = nullptr;
  const double back = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size()) return "'" + text + "' is not a whole number";
  if (!same_bits(back, x)) return "'" + text + "' reads back as another double";
  char shorter[400];  // %.{p}g of DBL_MAX, p < 17: at most 23 characters; room for the compiler's worst case
  for (int p = 1; p < significant_digits(text); ++p) {
    std::snprintf(shorter, sizeof shorter, "%.*g", p, x);
    if (same_bits(std::strtod(shorter, nullptr), x)) return "'" + text + "' is longer than '" + shorter + "'";
  }
  return "";
}

}  // namespace shearcell::testing
