// shearcell-analyze: offline analysis of shearcell run files (docs/analysis.md).
#include <iostream>
#include <string>
#include <vector>

#include "analysis/analyze_commands.hpp"

int main(int argc, char** argv) {
  return shearcell::analysis::analyze_main(std::vector<std::string>(argv + 1, argv + argc), std::cout, std::cerr);
}
