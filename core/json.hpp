#pragma once
// The JSON the programs print (--json, --summary json) and write (the walls' .vtk.series index):
// built as a Json (nlohmann::ordered_json: keys in the order added) and written by json_text on
// one line, `{"key": value, "key": [1, 2]}`. nlohmann writes the strings (escapes; bytes that are
// not UTF-8, as in a file name, become U+FFFD); every floating-point number is shortest_text's
// (core/text.hpp), a non-finite one null, -0 as -0.0. nlohmann's own dump() writes its numbers by
// Grisu2, which reads back but is not always the shortest (5,405 of 10^7 random doubles got more
// digits than needed) and writes 1e6 as 1000000.0.
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "core/text.hpp"

namespace shearcell {

using Json = nlohmann::ordered_json;

namespace json_detail {

inline void append(std::string& out, const Json& j) {
  const auto separated = [&](char open, char close, const auto& item) {
    out += open;
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (it != j.begin()) out += ", ";
      item(it);
    }
    out += close;
  };
  switch (j.type()) {
    case Json::value_t::object:
      separated('{', '}', [&](auto it) {
        out += Json(it.key()).dump(-1, ' ', false, Json::error_handler_t::replace);
        out += ": ";
        append(out, it.value());
      });
      return;
    case Json::value_t::array:
      separated('[', ']', [&](auto it) { append(out, *it); });
      return;
    case Json::value_t::number_float: {
      const double x = j.get<double>();
      // -0.0, not -0: readers take -0 for the integer 0 and lose the sign
      out += !std::isfinite(x) ? "null" : x == 0.0 && std::signbit(x) ? "-0.0" : shortest_text(x);
      return;
    }
    default:
      out += j.dump(-1, ' ', false, Json::error_handler_t::replace);
  }
}

}  // namespace json_detail

inline std::string json_text(const Json& j) {
  std::string out;
  json_detail::append(out, j);
  return out;
}

}  // namespace shearcell
