// Numbers as text (core/text.hpp shortest_text) and the JSON the programs print (core/json.hpp):
// every double reads back to the same bits, no shorter %.{p}g text does, integers print as
// integers, a non-finite number is null in JSON; JSON text parses (nlohmann) to what was built.
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "core/json.hpp"
#include "core/text.hpp"
#include "tests/support/shortest.hpp"

namespace shearcell {
namespace {

using testing::same_bits;
using testing::shortest_problem;
using testing::significant_digits;

double from_bits(std::uint64_t b) {
  double x;
  std::memcpy(&x, &b, sizeof x);
  return x;
}

// Finite doubles of every kind: random bit patterns (all magnitudes and signs), subnormals,
// integers (small, and up to 2^53 and beyond), numbers near 1 and the edges of the range.
std::vector<double> sample_doubles() {
  std::mt19937_64 rng(20260);
  const double lim = std::numeric_limits<double>::max(), tiny = std::numeric_limits<double>::denorm_min();
  std::vector<double> v{0.0,    -0.0,    1.0,          -1.0,         0.1,        1.0 / 3.0, 2.0 / 3.0,
                        0x1p53, -0x1p53, 0x1p53 - 1.0, 0x1p53 + 2.0, 1e15,       1e16,      1e17,
                        1e22,   1e23,    tiny,         -tiny,        3.0 * tiny, 0x1p-1022, 0x1p-1022 - tiny,
                        lim,    -lim,    0.0027,       123456789.125};
  v.push_back(std::nextafter(1.0, 2.0));
  v.push_back(std::nextafter(1.0, 0.0));
  for (int i = 0; i < 60000; ++i) {
    const double x = from_bits(rng());
    if (std::isfinite(x)) v.push_back(x);
  }
  for (int i = 0; i < 10000; ++i) v.push_back(from_bits(rng() & 0x800FFFFFFFFFFFFFull));  // subnormal or 0
  std::uniform_int_distribution<std::int64_t> big(-(std::int64_t{1} << 53), std::int64_t{1} << 53),
      small(-1000000, 1000000);
  for (int i = 0; i < 10000; ++i) {
    v.push_back(static_cast<double>(big(rng)));
    v.push_back(static_cast<double>(small(rng)));
    v.push_back(static_cast<double>(big(rng)) * 1024.0);  // integers beyond 2^53
  }
  std::uniform_real_distribution<double> unit(-2.0, 2.0);
  for (int i = 0; i < 10000; ++i) v.push_back(unit(rng));
  return v;
}

TEST(ShortestText, EveryDoubleReadsBackToItsBitsAndNoShorterTextDoes) {
  int checked = 0;
  for (const double x : sample_doubles()) {
    const std::string s = shortest_text(x);
    ASSERT_EQ(shortest_problem(x, s), "") << std::hexfloat << x;
    double back = 0.0;  // std::from_chars reads it the same as strtod
    const auto r = std::from_chars(s.data(), s.data() + s.size(), back);
    ASSERT_TRUE(r.ec == std::errc{} && r.ptr == s.data() + s.size() && same_bits(back, x)) << s;
    ++checked;
  }
  EXPECT_GT(checked, 100000);
}

TEST(ShortestText, ADecimalOfAtMost15DigitsComesBackAsTyped) {
  // 15 significant digits survive a double (DBL_DIG): what was typed is a round-trip decimal,
  // so the shortest has no more digits, and for these the same digits.
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> digits(1, 15), exponent(-290, 290);
  char typed[64];
  for (int i = 0; i < 20000; ++i) {
    const int k = digits(rng);
    std::uniform_int_distribution<std::int64_t> m(1, static_cast<std::int64_t>(std::pow(10.0, k)) - 1);
    std::int64_t mantissa = m(rng);
    while (mantissa % 10 == 0) mantissa /= 10;
    std::snprintf(typed, sizeof typed, "%llde%d", static_cast<long long>(mantissa), exponent(rng));
    const double x = std::strtod(typed, nullptr);
    const std::string s = shortest_text(x);
    ASSERT_EQ(shortest_problem(x, s), "") << typed;
    EXPECT_EQ(significant_digits(s), significant_digits(typed)) << typed << " printed " << s;
  }
}

TEST(ShortestText, IntegersPrintAsIntegersAndTheKnownCasesAsExpected) {
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<std::int64_t> big(-(std::int64_t{1} << 53) + 1, (std::int64_t{1} << 53) - 1);
  for (int i = 0; i < 20000; ++i) {
    const std::int64_t n = i < 2000 ? i - 1000 : big(rng);
    EXPECT_EQ(shortest_text(static_cast<double>(n)), std::to_string(n));
  }
  EXPECT_EQ(shortest_text(0.0027), "0.0027");  // %.17g: 0.0027000000000000001
  EXPECT_EQ(shortest_text(0.1 + 0.2), "0.30000000000000004");
  EXPECT_EQ(shortest_text(1e6), "1000000");  // not 1e+06
  EXPECT_EQ(shortest_text(0x1p53), "9.007199254740992e+15");
  EXPECT_EQ(shortest_text(1e17), "1e+17");
  EXPECT_EQ(shortest_text(-0.0), "-0");
  EXPECT_EQ(shortest_text(std::numeric_limits<double>::denorm_min()), "5e-324");
  EXPECT_EQ(shortest_text(std::nan("")), "nan");
  EXPECT_EQ(shortest_text(-std::numeric_limits<double>::infinity()), "-inf");
}

TEST(JsonText, NumbersReadBackToTheirBitsAndNonFiniteOnesAreNull) {
  const std::vector<double> xs = sample_doubles();
  const Json doc = {{"values", xs},
                    {"nan", std::nan("")},
                    {"inf", std::numeric_limits<double>::infinity()},
                    {"minus_inf", -std::numeric_limits<double>::infinity()},
                    {"in_array", {1.5, std::nan(""), 2.0}}};
  const std::string text = json_text(doc);
  const auto count = [&](const std::string& word) {
    int n = 0;
    for (auto at = text.find(word); at != std::string::npos; at = text.find(word, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count("nan"), 1);  // the keys only
  EXPECT_EQ(count("inf"), 2);
  EXPECT_EQ(count("null"), 4);
  const nlohmann::json back = nlohmann::json::parse(text);
  ASSERT_EQ(back["values"].size(), xs.size());
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const nlohmann::json& v = back["values"][i];
    ASSERT_TRUE(v.is_number()) << v;
    ASSERT_TRUE(same_bits(v.get<double>(), xs[i])) << v << " " << std::hexfloat << xs[i];
    ASSERT_EQ(shortest_problem(xs[i], json_text(xs[i])), "");  // nlohmann's own dump() fails this
  }
  EXPECT_TRUE(back["nan"].is_null());
  EXPECT_TRUE(back["inf"].is_null());
  EXPECT_TRUE(back["minus_inf"].is_null());
  EXPECT_EQ(back["in_array"], nlohmann::json::parse("[1.5, null, 2]"));
}

TEST(JsonText, StringsKeysAndOrderComeBackAsBuilt) {
  std::string every_ascii;
  for (int c = 1; c < 128; ++c) every_ascii += static_cast<char>(c);
  const std::string utf8 =
      "\xCE\xBC = 0.5 \xE2\x9F\xA8"
      "d\xE2\x9F\xA9";  // "μ = 0.5 ⟨d⟩"
  Json doc = {{"zeta", every_ascii},
              {"alpha", utf8},
              {"quote\"key", "x"},
              {"empty", Json::object()},
              {"list", Json::array()},
              {"big", std::numeric_limits<std::uint64_t>::max()},
              {"small", std::numeric_limits<std::int64_t>::min()},
              {"yes", true},
              {"none", nullptr}};
  const std::string text = json_text(doc);
  EXPECT_EQ(text.find('\n'), std::string::npos);  // one line
  EXPECT_EQ(text.rfind("{\"zeta\": ", 0), 0u) << text;
  const Json back = Json::parse(text);
  EXPECT_EQ(back, doc);
  std::vector<std::string> keys;
  for (auto it = back.begin(); it != back.end(); ++it) keys.push_back(it.key());
  EXPECT_EQ(keys,
            (std::vector<std::string>{"zeta", "alpha", "quote\"key", "empty", "list", "big", "small", "yes", "none"}));
  // Bytes that are not UTF-8 (a file name may hold them) become U+FFFD: still a JSON document.
  const Json bad = Json::parse(json_text({{"file", std::string("run\xFF.h5")}}));
  EXPECT_EQ(bad["file"], "run\xEF\xBF\xBD.h5");
}

}  // namespace
}  // namespace shearcell
