// libFuzzer target: the run file's writer side, what `shearcell resume` does to a run.h5 before it
// goes on (RunFileWriter::open_append, truncate_to the checkpoint's lengths) and the appends,
// flushes and close of the run that follows.
//
// Inputs as fuzz_run_file's: raw bytes (the file), or "SCED" + bytes choosing structure-aware edits
// (fuzz/h5_edit.hpp) of a small valid run file, here in chunks that extend as the writer's do; the
// bytes left choose the lengths to truncate to and the records appended. Checked, for every input:
//  - every call either succeeds or throws FileError;
//  - a refused open_append or truncate_to changes nothing the reader sees (lengths and every
//    record): a refused resume loses no data;
//  - after a successful sequence the reader opens the file, every table holds the rows kept by the
//    truncation unchanged followed by the appended rows, bit for bit.
#include <fuzzer/FuzzedDataProvider.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "checkpoints/run_file.hpp"
#include "core/error.hpp"
#include "fuzz/fuzz_support.hpp"
#include "fuzz/h5_edit.hpp"
#include "fuzz/run_file_base.hpp"

namespace {

using namespace shearcell;

const fuzz::BaseRunFile& base() {
  static const fuzz::BaseRunFile b = fuzz::base_run_file(/*contiguous=*/false);
  return b;
}

[[noreturn]] void finding(const std::string& what) {
  std::fprintf(stderr, "fuzz_run_append: %s\n", what.c_str());
  std::abort();
}

// Bytes of a value, so that rows compare bit for bit (NaN included).
template <class T> void put(std::string& s, const T& v) { s.append(reinterpret_cast<const char*>(&v), sizeof v); }
template <class T> void put_all(std::string& s, const std::vector<T>& v) {
  put(s, v.size());
  for (const T& x : v) put(s, x);
}

std::string encode(const WallRecord& w) {
  std::string s;
  put(s, w.t), put(s, w.wall), put(s, w.glued), put(s, w.pid), put(s, w.d), put(s, w.x), put(s, w.y), put(s, w.z);
  put(s, w.jx), put(s, w.jy), put(s, w.jz), put(s, w.vb);
  return s;
}
std::string encode(const SeriesRow& r) {
  static_assert(sizeof(SeriesRow) == 20 * 8, "SeriesRow: no padding");
  std::string s;
  put(s, r);
  return s;
}
std::string encode(const ControllerRow& r) {
  static_assert(sizeof(ControllerRow) == 4 * 8, "ControllerRow: no padding");
  std::string s;
  put(s, r);
  return s;
}
std::string encode(const ProfileBins& b) {
  std::string s;
  for (const auto* v : {&b.nu, &b.vtheta, &b.vtheta_scaled, &b.d, &b.count}) put_all(s, *v);
  return s;
}
std::string encode(const ProfileWindow& w) {
  std::string s;
  put(s, w.t_from), put(s, w.t_to), put(s, w.n_samples);
  return s + encode(w.y) + encode(w.r);
}
std::string encode_snapshot(double t, const std::vector<double>& r, const std::vector<double>& v,
                            const std::vector<double>& w) {
  std::string s;
  put(s, t);
  put_all(s, r), put_all(s, v), put_all(s, w);
  return s;
}

// What the reader sees of a file: each table's rows (nullopt where its read fails).
using Rows = std::optional<std::vector<std::string>>;
struct View {
  bool opened = false;
  RunLengths lengths;
  Rows walls, series, controller, windows, snapshots;
  std::string why;  // the reader's errors, for the findings' messages
  bool operator==(const View& o) const {
    return opened == o.opened && lengths == o.lengths && walls == o.walls && series == o.series &&
           controller == o.controller && windows == o.windows && snapshots == o.snapshots;
  }
};

std::string* g_why = nullptr;

template <class F> Rows rows_of(F&& read) {
  try {
    return read();
  } catch (const FileError& e) {
    if (g_why) *g_why += std::string(" [") + e.what() + "]";
    return std::nullopt;
  } catch (const std::exception& e) {
    fuzz::unexpected("fuzz_run_append (reader)", &e);
  }
}

View view(const std::filesystem::path& path) {
  View v;
  std::optional<RunFileReader> reader;
  try {
    reader.emplace(path);
  } catch (const FileError&) {
    return v;
  } catch (const std::exception& e) {
    fuzz::unexpected("fuzz_run_append (reader)", &e);
  }
  const RunFileReader& r = *reader;
  v.opened = true;
  g_why = &v.why;
  v.lengths = r.lengths();
  v.walls = rows_of([&] {
    const WallColumns c = r.read_walls();
    std::vector<std::string> out;
    for (std::size_t i = 0; i < c.size(); ++i) out.push_back(encode(c[i]));
    return out;
  });
  v.series = rows_of([&] {
    std::vector<std::string> out;
    for (const SeriesRow& row : r.series()) out.push_back(encode(row));
    return out;
  });
  v.controller = rows_of([&] {
    std::vector<std::string> out;
    for (const ControllerRow& row : r.controller()) out.push_back(encode(row));
    return out;
  });
  v.windows = rows_of([&] {
    std::vector<std::string> out;
    for (const ProfileWindow& w : r.profiles().windows) out.push_back(encode(w));
    return out;
  });
  v.snapshots = rows_of([&] {
    std::vector<std::string> out;
    const std::vector<double> times = r.snapshot_times();
    for (std::uint64_t k = 0; k < times.size(); ++k) {
      const Snapshot s = r.snapshot(k);
      out.push_back(encode_snapshot(s.t, s.r, s.v, s.w));
    }
    return out;
  });
  g_why = nullptr;
  return v;
}

// A value for a record: finite (NaN would still compare by its bits, but the writer never sees one).
double value(FuzzedDataProvider& in) {
  const double x = in.ConsumeFloatingPoint<double>();
  return std::isfinite(x) ? x : 0.5;
}

struct Expected {
  std::vector<std::string> walls, series, controller, windows, snapshots;
};

// The writer's sequence; returns the appended rows, or nullopt where a call refused (FileError).
std::optional<Expected> write(const std::filesystem::path& path, const View& before, FuzzedDataProvider& in,
                              RunLengths& kept) {
  std::optional<RunFileWriter> w;
  try {
    w.emplace(RunFileWriter::open_append(path));
  } catch (const FileError&) {
    if (view(path) != before) finding("a refused open_append changed what the reader sees");
    return std::nullopt;
  }
  const RunLengths l0 = w->lengths();
  if (before.opened && l0 != before.lengths) finding("open_append's lengths differ from the reader's");
  // The checkpoint's lengths: at most the file's (resume), sometimes more (a checkpoint newer than the file).
  const auto pick = [&](std::uint64_t n) { return in.ConsumeIntegralInRange<std::uint64_t>(0, n + (in.ConsumeBool() ? 1 : 0)); };
  RunLengths cut{pick(l0.walls), pick(l0.series), pick(l0.controller), pick(l0.profiles), pick(l0.snapshots)};
  const bool longer = cut.walls > l0.walls || cut.series > l0.series || cut.controller > l0.controller ||
                      cut.profiles > l0.profiles || cut.snapshots > l0.snapshots;
  try {
    w->truncate_to(cut);
  } catch (const FileError&) {
    if (!longer) finding("truncate_to refused lengths the file holds");
    w.reset();
    if (view(path) != before) finding("a refused truncate_to changed what the reader sees");
    return std::nullopt;
  }
  if (longer) finding("truncate_to accepted lengths beyond the file's");
  kept = cut;
  Expected e;
  try {
    const int walls = in.ConsumeIntegralInRange(0, 40), rows = in.ConsumeIntegralInRange(0, 3);
    for (int k = 0; k < walls; ++k) {
      const WallRecord r{value(in), in.ConsumeIntegral<std::uint8_t>(), in.ConsumeIntegral<std::uint8_t>(),
                         in.ConsumeIntegral<std::int32_t>(), value(in), value(in), value(in), value(in),
                         value(in), value(in), value(in), value(in)};
      w->append_wall(r);
      e.walls.push_back(encode(r));
    }
    for (int k = 0; k < rows; ++k) {
      SeriesRow s;
      s.t = value(in), s.ke_trans = value(in), s.events = in.ConsumeIntegral<std::int64_t>(), s.yb = value(in);
      w->append_series(s);
      e.series.push_back(encode(s));
      const ControllerRow c{value(in), value(in), value(in), value(in)};
      w->append_controller(c);
      e.controller.push_back(encode(c));
      ProfileWindow win;
      win.t_from = value(in), win.t_to = value(in), win.n_samples = in.ConsumeIntegral<std::int64_t>();
      for (auto [bins, n] : {std::pair{&win.y, w->ybins()}, std::pair{&win.r, w->rbins()}})
        for (auto* v : {&bins->nu, &bins->vtheta, &bins->vtheta_scaled, &bins->d, &bins->count})
          for (int b = 0; b < n; ++b) v->push_back(value(in));
      w->append_profile(win);
      e.windows.push_back(encode(win));
      if (in.ConsumeBool()) (void)w->flush();
    }
    // A snapshot only where the file's particle count is one a resumed run could hold.
    if (w->snapshot_particles() <= 4096 && in.ConsumeBool()) {
      const std::size_t n = 3 * static_cast<std::size_t>(w->snapshot_particles());
      std::vector<double> r(n), v(n), om(n);
      for (auto* a : {&r, &v, &om})
        for (double& x : *a) x = value(in);
      const double t = value(in);
      w->append_snapshot(t, r, v, om);
      e.snapshots.push_back(encode_snapshot(t, r, v, om));
    }
    w->set_t_end(value(in));
    w->close();
  } catch (const FileError&) {
    return std::nullopt;  // a write the damaged file refused (its own error line): nothing to compare
  }
  return e;
}

void check_appended(const char* table, const Rows& before, const Rows& after, const std::string& why,
                    std::uint64_t kept, const std::vector<std::string>& appended) {
  // A table the reader refused before (damage the writer does not touch, e.g. missing bin edges)
  // may stay unreadable; one it read must still read.
  if (!after) {
    if (before) finding(std::string("the ") + table + " table cannot be read after a successful append:" + why);
    return;
  }
  if (after->size() != kept + appended.size())
    finding(std::string("the ") + table + " table holds " + std::to_string(after->size()) + " rows, expected " +
            std::to_string(kept) + " kept + " + std::to_string(appended.size()) + " appended");
  if (before)
    for (std::uint64_t k = 0; k < kept; ++k)
      if ((*after)[k] != (*before)[k]) finding(std::string("the ") + table + " table's kept row " + std::to_string(k) + " changed");
  for (std::size_t k = 0; k < appended.size(); ++k)
    if ((*after)[kept + k] != appended[k])
      finding(std::string("the ") + table + " table's appended row " + std::to_string(k) + " reads back differently");
}

void exercise(const std::filesystem::path& path, FuzzedDataProvider& in) {
  const View before = view(path);
  RunLengths kept;
  std::optional<Expected> e;
  try {
    e = write(path, before, in, kept);
  } catch (const std::exception& ex) {
    fuzz::unexpected("fuzz_run_append", &ex);
  } catch (...) {
    fuzz::unexpected("fuzz_run_append", nullptr);
  }
  if (!e) return;
  const View after = view(path);
  if (!after.opened) finding("the reader cannot open the file after a successful append");
  check_appended("walls", before.walls, after.walls, after.why, kept.walls, e->walls);
  check_appended("series", before.series, after.series, after.why, kept.series, e->series);
  check_appended("controller", before.controller, after.controller, after.why, kept.controller, e->controller);
  check_appended("profile windows", before.windows, after.windows, after.why, kept.profiles, e->windows);
  check_appended("snapshots", before.snapshots, after.snapshots, after.why, kept.snapshots, e->snapshots);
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
    fuzz::apply_edits(path, b.objects, in);
    exercise(path, in);
  } else {
    // Raw bytes: the file is the input, the writer's choices come from its last bytes.
    fuzz::write_bytes(path, data, size);
    FuzzedDataProvider in(data + size / 2, size - size / 2);
    exercise(path, in);
  }
  return 0;
}
