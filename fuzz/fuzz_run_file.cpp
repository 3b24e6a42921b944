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
#include "engine/core/error.hpp"
#include "engine/scene/config.hpp"
#include "fuzz/fuzz_support.hpp"
#include "fuzz/h5_edit.hpp"

namespace {

using namespace shearcell;

struct Base {
  std::vector<std::uint8_t> bytes;
  std::vector<fuzz::H5Object> objects;
};

// A small run file with every table non-empty: 3 particles, 2 y bins, 1 shell, one glued particle.
const Base& base() {
  static const Base b = [] {
    Base out;
    const auto path = fuzz::scratch_dir() / "base-run.h5";
    RunHeader h;
    h.config = to_ini(parse_config_text("", {"particles.n=3"}));
    h.n_particles = 3;
    h.r_inner = 8, h.r_outer = 12, h.height = 5, h.y_top = 5;
    h.top_omega = 10, h.bottom_angular_frequency = 230, h.wall_period = 2 * M_PI / 230, h.t_end = 0.1;
    RunLayout layout;
    layout.y_edges = {0, 2.5, 5};
    layout.r_edges = {8, 12};
    layout.diameters = {1, 0.9, 1.1};
    layout.glued = {{8.5}, {5}, {0}, {1}};
    RunFileWriter w = RunFileWriter::create(path, h, layout);
    for (int i = 0; i < 5; ++i) {
      w.append_wall(WallRecord{0.01 * i, std::uint8_t(i % 4), std::uint8_t(i == 2), i % 3, 1.0, 9, 1, 2, 0.1, 0.2, 0.3, 0});
      SeriesRow s;
      s.t = 0.02 * i;
      s.events = i;
      w.append_series(s);
      w.append_controller(ControllerRow{0.02 * i, 0, 0, 1});
    }
    ProfileWindow win;
    win.t_to = 0.05;
    win.n_samples = 2;
    win.y = {{0.4, 0.5}, {1, 2}, {0.1, 0.2}, {1, 1}, {3, 4}};
    win.r = {{0.45}, {1.5}, {0.15}, {1}, {7}};
    w.append_profile(win);
    const std::vector<double> r(9, 1.0), v(9, 0.5), om(9, 0.0);
    w.append_snapshot(0.05, r, v, om);
    w.set_t_end(0.1);
    w.close();
    // The writer's 64 Ki-row compressed chunks cost megabytes of (sanitized) allocations per
    // read; the same file laid out contiguously is 5x smaller and 100x faster to fuzz, and the
    // reader must not care about the layout. Kept as written if h5repack (hdf5-tools) is missing.
    const auto small = fuzz::scratch_dir() / "base-run-contiguous.h5";
    const std::string repack = "h5repack -f NONE -l CONTI '" + path.string() + "' '" + small.string() + "' 2>/dev/null";
    if (std::system(repack.c_str()) == 0) std::filesystem::rename(small, path);
    std::ifstream in(path, std::ios::binary);
    out.bytes.assign(std::istreambuf_iterator<char>(in), {});
    out.objects = fuzz::list_objects(path);
    return out;
  }();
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
    const Base& b = base();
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
