// libFuzzer target: the run-file reader (RunFileReader and every accessor the analysis uses).
//
// Two kinds of input:
//  - raw: the input bytes are the file (seeds: real run.h5 files made by scripts/fuzz.sh), which
//    exercises libhdf5's own parsing of damaged files as much as ours;
//  - "SCED" + bytes: structure-aware edits (fuzz/h5_edit.hpp) applied to a small valid run file
//    built once at start-up, so the reader meets valid HDF5 whose schema is wrong.
// Checked: opening and every read either succeed or throw FileError; nothing else escapes.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "checkpoints/run_file.hpp"
#include "core/error.hpp"
#include "engine/scene/config.hpp"
#include "fuzz/fuzz_support.hpp"
#include "fuzz/h5_edit.hpp"
#include "fuzz/run_file_base.hpp"

namespace {

using namespace shearcell;

const fuzz::BaseRunFile& base() {
  static const fuzz::BaseRunFile b = fuzz::base_run_file(/*contiguous=*/true);
  return b;
}

// Runs one read; FileError is the expected failure, anything else aborts.
template <class F> void attempt(F&& f) {
  try {
    f();
  } catch (const FileError&) {
  } catch (const std::exception& e) {
    fuzz::unexpected("fuzz_run_file", &e);
  } catch (...) {
    fuzz::unexpected("fuzz_run_file", nullptr);
  }
}

void exercise(const std::filesystem::path& path, double probe_time) {
  std::unique_ptr<RunFileReader> reader;
  attempt([&] { reader = std::make_unique<RunFileReader>(path); });
  if (!reader) return;
  const RunFileReader& r = *reader;
  const RunLengths l = r.lengths();
  attempt([&] {
    // resume and analyze parse the stored configuration: InputError is its clean failure.
    try {
      (void)parse_config_text(r.header().config, {});
    } catch (const InputError&) {
    }
  });
  attempt([&] { (void)r.read_walls(0, std::min<std::uint64_t>(r.wall_count(), 64)); });
  attempt([&] {
    WallLogCursor c = r.walls(3, 1);
    WallColumns cols;
    for (int k = 0; k < 4 && c.next(cols); ++k) {
    }
  });
  attempt([&] { (void)r.wall_lower_bound(probe_time); });
  attempt([&] { (void)r.series(); });
  attempt([&] { (void)r.controller(); });
  attempt([&] { (void)r.profiles(); });
  attempt([&] { (void)r.snapshot_times(); });
  attempt([&] { (void)r.snapshot_diameters(); });
  attempt([&] { (void)r.snapshot(0); });
  attempt([&] { (void)r.snapshot(l.snapshots ? l.snapshots - 1 : 0); });
  attempt([&] { (void)r.glued(); });
  attempt([&] { (void)r.column<double>("/series/t"); });
  attempt([&] { (void)r.column<std::uint8_t>("/log/walls/wall"); });
  attempt([&] { (void)r.column<std::int32_t>("/log/walls/pid"); });
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  (void)base();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = fuzz::scratch_dir() / "input-run.h5";
  if (size >= 4 && std::memcmp(data, "SCED", 4) == 0) {
    FuzzedDataProvider in(data + 4, size - 4);
    const fuzz::BaseRunFile& b = base();
    fuzz::write_bytes(path, b.bytes.data(), b.bytes.size());
    const double probe = in.ConsumeFloatingPoint<double>();
    fuzz::apply_edits(path, b.objects, in);
    exercise(path, probe);
  } else {
    fuzz::write_bytes(path, data, size);
    exercise(path, 0.05);
  }
  return 0;
}
