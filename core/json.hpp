#pragma once
// A JSON object writer for the one-line summaries the programs print (--json).
#include <cmath>
#include <cstdio>
#include <span>
#include <sstream>
#include <string>

namespace shearcell {

class JsonObject {
 public:
  JsonObject& add(const std::string& key, double v) { return raw(key, number(v)); }
  JsonObject& add(const std::string& key, long long v) { return raw(key, std::to_string(v)); }
  JsonObject& add(const std::string& key, unsigned long long v) { return raw(key, std::to_string(v)); }
  JsonObject& add(const std::string& key, int v) { return raw(key, std::to_string(v)); }
  JsonObject& add(const std::string& key, const std::string& v) { return raw(key, quote(v)); }
  JsonObject& add(const std::string& key, const char* v) { return raw(key, quote(v)); }
  JsonObject& add(const std::string& key, const JsonObject& v) { return raw(key, v.str()); }
  // An array of numbers (non-finite values as null).
  JsonObject& add(const std::string& key, std::span<const double> v) {
    std::string a = "[";
    for (std::size_t i = 0; i < v.size(); ++i) a += (i ? ", " : "") + number(v[i]);
    return raw(key, a + "]");
  }
  // An array of strings, or of objects (`shearcell keys --json`, `shearcell config --json`).
  JsonObject& add(const std::string& key, std::span<const std::string> v) {
    std::string a = "[";
    for (std::size_t i = 0; i < v.size(); ++i) a += (i ? ", " : "") + quote(v[i]);
    return raw(key, a + "]");
  }
  JsonObject& add(const std::string& key, std::span<const JsonObject> v) {
    std::string a = "[";
    for (std::size_t i = 0; i < v.size(); ++i) a += (i ? ", " : "") + v[i].str();
    return raw(key, a + "]");
  }
  std::string str() const { return "{" + body_ + "}"; }

  static std::string number(double v) {
    char buf[40];
    if (std::isfinite(v)) std::snprintf(buf, sizeof buf, "%.17g", v);
    else std::snprintf(buf, sizeof buf, "null");
    return buf;
  }
  static std::string quote(const std::string& s) {
    std::string out = "\"";
    for (char c : s) {
      if (c == '"' || c == '\\') { out += '\\'; out += c; }
      else if (c == '\n') out += "\\n";
      else if (static_cast<unsigned char>(c) < 0x20) { char b[8]; std::snprintf(b, sizeof b, "\\u%04x", c); out += b; }
      else out += c;
    }
    return out + "\"";
  }

 private:
  JsonObject& raw(const std::string& key, const std::string& value) {
    if (!body_.empty()) body_ += ", ";
    body_ += quote(key) + ": " + value;
    return *this;
  }
  std::string body_;
};

}  // namespace shearcell
