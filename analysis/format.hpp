#pragma once
// Numbers in error messages and provenance: 12 significant digits.
#include <sstream>
#include <string>

namespace shearcell::analysis {

inline std::string fmt(double v) {
  std::ostringstream s;
  s.precision(12);
  s << v;
  return s.str();
}

}  // namespace shearcell::analysis
