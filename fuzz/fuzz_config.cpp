// libFuzzer target: the configuration parser (INI text with includes, then --set overrides).
//
// Input: INI text; the lines after a line "--set" (if any) are overrides, one section.key=value
// a line. Includes resolve relative to a scratch directory holding base.ini (a valid fragment),
// cycle.ini (includes itself) and bad.ini (a bad value), so include chains are reached too.
//
// Checked: parsing either succeeds or throws InputError / FileError with a non-empty one-line
// message; a parsed configuration written back with to_ini reads back to an equal Config.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.hpp"
#include "engine/scene/config.hpp"
#include "fuzz/fuzz_support.hpp"

namespace {

const std::string& include_dir() {
  static const std::string dir = [] {
    const auto d = shearcell::fuzz::scratch_dir() / "includes" / "recipe";
    std::filesystem::create_directories(d);
    std::error_code ec;
    std::filesystem::copy(std::filesystem::path(SHEARCELL_SOURCE_DIR) / "recipes" / "configs",
                          d.parent_path() / "configs", ec);
    auto put = [&](const char* name, std::string_view text) {
      shearcell::fuzz::write_bytes(d / name, reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
    };
    put("base.ini", "[particles]\nn = 500\nd_min = 0.95\n[cell]\nr_outer = 14\n");
    put("cycle.ini", "include = cycle.ini\n");
    put("bad.ini", "[bottom]\nmode = wobbly\n");
    put("nested.ini", "include = base.ini\n[top]\nomega = 5\n");
    return d.string();
  }();
  return dir;
}

void check_message(const char* kind, const std::exception& e) {
  const std::string_view m = e.what();
  if (m.empty() || m.find('\n') != std::string_view::npos) {
    std::fprintf(stderr, "fuzz_config: %s message is not one non-empty line: [%s]\n", kind, e.what());
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace shearcell;
  const std::string input(reinterpret_cast<const char*>(data), size);
  std::string text;
  std::vector<std::string> overrides;
  const std::size_t mark = input.starts_with("--set\n") ? 0 : input.find("\n--set\n");
  if (mark == std::string::npos) {
    text = input;
  } else {
    text = input.substr(0, mark);
    std::size_t pos = mark + (mark == 0 ? 6 : 7);
    while (pos <= input.size()) {
      const std::size_t end = std::min(input.find('\n', pos), input.size());
      if (end > pos) overrides.push_back(input.substr(pos, end - pos));
      pos = end + 1;
    }
  }
  Config config;
  try {
    config = parse_config_text(text, overrides, include_dir());
  } catch (const InputError& e) {
    check_message("InputError", e);
    return 0;
  } catch (const FileError& e) {
    check_message("FileError", e);
    return 0;
  } catch (const std::exception& e) {
    fuzz::unexpected("fuzz_config", &e);
  } catch (...) {
    fuzz::unexpected("fuzz_config", nullptr);
  }
  // The resolved configuration must survive its own INI round trip exactly.
  const std::string ini = to_ini(config);
  try {
    if (!(parse_config_text(ini, {}) == config)) {
      std::fprintf(stderr, "fuzz_config: to_ini round trip changed the configuration:\n%s\n", ini.c_str());
      std::abort();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_config: to_ini output does not parse back: %s\n%s\n", e.what(), ini.c_str());
    std::abort();
  }
  return 0;
}
