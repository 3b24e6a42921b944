#include "checkpoints/run_file.hpp"

#include <algorithm>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <utility>
#include <variant>

#include "checkpoints/chunk_map.hpp"
#include "checkpoints/h5.hpp"
#include "checkpoints/units.hpp"
#include "core/error.hpp"
#include "physics/cell_model.hpp"

#ifndef SHEARCELL_VERSION
#define SHEARCELL_VERSION "unknown"
#endif

namespace shearcell {

ProfileWindow profile_window(const ProfileWindowMeans& m) {
  ProfileWindow w;
  w.t_from = m.t_from;
  w.t_to = m.t_to;
  w.n_samples = m.samples;
  for (const auto& [from, to] : {std::pair{&m.y, &w.y}, std::pair{&m.r, &w.r}}) {
    to->nu = from->nu;
    to->vtheta = from->vtheta;
    to->vtheta_scaled = from->vtheta_scaled;
    to->d = from->d;
    to->count = from->count;
  }
  return w;
}

// ------------------------------------------------------------------------------- WallColumns

void WallColumns::push_back(const WallRecord& r) {
  t.push_back(r.t);
  wall.push_back(r.wall);
  glued.push_back(r.glued);
  pid.push_back(r.pid);
  d.push_back(r.d);
  x.push_back(r.x);
  y.push_back(r.y);
  z.push_back(r.z);
  jx.push_back(r.jx);
  jy.push_back(r.jy);
  jz.push_back(r.jz);
  vb.push_back(r.vb);
}

void WallColumns::clear() {
  for (auto* v : {&t, &d, &x, &y, &z, &jx, &jy, &jz, &vb}) v->clear();
  wall.clear();
  glued.clear();
  pid.clear();
}

void WallColumns::reserve(std::size_t n) {
  for (auto* v : {&t, &d, &x, &y, &z, &jx, &jy, &jz, &vb}) v->reserve(n);
  wall.reserve(n);
  glued.reserve(n);
  pid.reserve(n);
}

namespace {

// ------------------------------------------------------------------------------------ schema
// One table per row type: its datasets in order, each with its name, units and the row member it
// holds. The writer and the reader both walk these lists, so they cannot disagree.

constexpr const char* kLength = "<d>";
constexpr const char* kVelocity = "<d>/s";
constexpr const char* kImpulse = "rho_s <d>^4/s";
constexpr const char* kEnergy = "rho_s <d>^5/s^2";
constexpr const char* kAngularMomentum = "rho_s <d>^5/s";
constexpr const char* kStress = "rho_s <d>^2/s^2";

template <class Row> using Member = std::variant<double Row::*, std::int64_t Row::*>;
template <class Row> struct Field {
  const char* name;
  const char* units;
  Member<Row> member;
};

using WallMember = std::variant<std::vector<double> WallColumns::*, std::vector<std::uint8_t> WallColumns::*,
                                std::vector<std::int32_t> WallColumns::*>;
struct WallField {
  const char* name;
  const char* units;
  WallMember member;
  bool compress;  // deflate + shuffle
};

// The contact point, impulse and diameter columns are stored without deflate: their bits are
// nearly random, deflate saved ~10 % of them at ~1 us per logged collision, a sixth of the
// engine's time per collision (docs/journal/performance-rounds.md §8.3); the other columns compress several-fold.
const WallField wall_fields[] = {
    {"t", "s", &WallColumns::t, true},           {"wall", "enum", &WallColumns::wall, true},
    {"glued", "1", &WallColumns::glued, true},   {"pid", "id", &WallColumns::pid, true},
    {"d", kLength, &WallColumns::d, false},      {"x", kLength, &WallColumns::x, false},
    {"y", kLength, &WallColumns::y, false},      {"z", kLength, &WallColumns::z, false},
    {"jx", kImpulse, &WallColumns::jx, false},   {"jy", kImpulse, &WallColumns::jy, false},
    {"jz", kImpulse, &WallColumns::jz, false},   {"vb", kVelocity, &WallColumns::vb, true},
};

const Field<SeriesRow> series_fields[] = {
    {"t", "s", &SeriesRow::t},
    {"ke_trans", kEnergy, &SeriesRow::ke_trans},
    {"ke_rot", kEnergy, &SeriesRow::ke_rot},
    {"scaled_energy", "1", &SeriesRow::scaled_energy},
    {"Ly", kAngularMomentum, &SeriesRow::Ly},
    {"work_top", kEnergy, &SeriesRow::work_top},
    {"work_bottom", kEnergy, &SeriesRow::work_bottom},
    {"work_inner", kEnergy, &SeriesRow::work_inner},
    {"work_outer", kEnergy, &SeriesRow::work_outer},
    {"work_glued", kEnergy, &SeriesRow::work_glued},
    {"dissipated_pp", kEnergy, &SeriesRow::dissipated_pp},
    {"torque_top", kAngularMomentum, &SeriesRow::torque_top},
    {"torque_bottom", kAngularMomentum, &SeriesRow::torque_bottom},
    {"torque_inner", kAngularMomentum, &SeriesRow::torque_inner},
    {"torque_outer", kAngularMomentum, &SeriesRow::torque_outer},
    {"torque_glued", kAngularMomentum, &SeriesRow::torque_glued},
    {"events", "count", &SeriesRow::events},
    {"collisions_pp", "count", &SeriesRow::collisions_pp},
    {"collisions_wall", "count", &SeriesRow::collisions_wall},
    {"yb", kLength, &SeriesRow::yb},
};

const Field<ControllerRow> controller_fields[] = {
    {"t", "s", &ControllerRow::t},
    {"yb", kLength, &ControllerRow::yb},
    {"vb", kVelocity, &ControllerRow::vb},
    {"sigma", kStress, &ControllerRow::sigma},
};

const Field<ProfileWindow> window_fields[] = {
    {"t_from", "s", &ProfileWindow::t_from},
    {"t_to", "s", &ProfileWindow::t_to},
    {"n_samples", "count", &ProfileWindow::n_samples},
};

struct BinField {
  const char* name;
  const char* units;
  std::vector<double> ProfileBins::*member;
};
const BinField bin_fields[] = {
    {"nu", "1", &ProfileBins::nu},
    {"vtheta", kVelocity, &ProfileBins::vtheta},
    {"vtheta_scaled", "1", &ProfileBins::vtheta_scaled},
    {"d", kLength, &ProfileBins::d},
    {"count", "count", &ProfileBins::count},
};

// Rows per buffer and per chunk on disk: the writer flushes a full buffer in whole chunks. The
// wall log buffers kWallChunk records ...
constexpr std::size_t kWallChunk = 65536;
// ... and stores them in chunks of kWallFileChunk: a full buffer is eight whole chunks. A flush
// (at a checkpoint or the run's end) writes the last, partial chunk of each column whole, and
// the next write reads it back: 8192 rows (64 KiB of a double column) keep that cost small.
constexpr std::size_t kWallFileChunk = 8192;
static_assert(kWallChunk % kWallFileChunk == 0, "a full buffer is whole chunks");
constexpr std::size_t kRowChunk = 4096;
constexpr std::size_t kWindowChunk = 256;

template <class F> h5::Dataset create_column(h5::Group& g, const char* name, const char* units,
                                             const h5::DatasetOptions& opt) {
  h5::Dataset ds = g.create_dataset<F>(name, opt);
  ds.set_attr("units", units);
  return ds;
}

template <class V> using Elem = typename std::remove_cvref_t<V>::value_type;

// The datasets of one table, all of the same length `on_disk` (plus what is buffered).
struct Table {
  std::vector<h5::Dataset> columns;
  std::uint64_t on_disk = 0;

  // The shortest column: a writer killed between the appends of one flush leaves them uneven.
  std::uint64_t shortest() const {
    if (columns.empty()) return 0;
    std::uint64_t n = columns.front().rows();
    for (const auto& c : columns) n = std::min(n, c.rows());
    return n;
  }
  // FileError if a column is shorter than n (nothing is changed then).
  void check_holds(std::uint64_t n) const {
    for (const auto& c : columns)
      if (c.rows() < n)
        throw FileError(c.where() + ": has " + std::to_string(c.rows()) + " rows, fewer than the " +
                        std::to_string(n) + " the checkpoint expects (run file older than the checkpoint?)");
  }
  void truncate(std::uint64_t n) {
    check_holds(n);
    for (auto& c : columns) c.resize(n);
    on_disk = n;
  }
};

// A checksum failure in rows of a table, told with the times those rows cover (from the table's
// time column `times`; when that column is the damaged one, the rows' neighbours bound them).
[[noreturn]] void rethrow_with_times(const h5::ChecksumError& e, const h5::Dataset& times) {
  std::string span;
  try {
    const std::uint64_t n = times.rows();
    const bool own = times.path() == e.dataset;
    const std::uint64_t a = own ? (e.row0 > 0 ? e.row0 - 1 : e.row0) : e.row0;
    const std::uint64_t b = own ? std::min(e.row1, n - 1) : e.row1 - 1;
    if (n > 0 && a < n && b < n && !(own && a == e.row0 && b + 1 == e.row1)) {
      double ta = 0.0, tb = 0.0;
      times.read_into(a, a + 1, &ta);
      times.read_into(b, b + 1, &tb);
      std::ostringstream m;
      m.precision(6);
      m << (own ? " (between t = " : " (t = ") << ta << (own ? " and " : " ... ") << tb << " s)";
      span = m.str();
    }
  } catch (const FileError&) {
    // The times are damaged too: the rows alone say where.
  }
  const std::string what = e.what();
  const std::string rows = "rows [" + std::to_string(e.row0) + ", " + std::to_string(e.row1) + ")";
  const std::size_t at = what.find(rows);
  throw h5::ChecksumError(at == std::string::npos ? what : what.substr(0, at + rows.size()) + span +
                                                               what.substr(at + rows.size()),
                          e.dataset, e.row0, e.row1);
}

// A table column holds one value per row: a damaged file with a 2-D dataset (or one of zero
// width) in its place is refused, not indexed past its end.
h5::Dataset open_column(const h5::Group& g, const std::string& name) {
  h5::Dataset ds = g.open_dataset(name);
  if (!ds.row_dims().empty())
    throw FileError(ds.where() + ": has " + std::to_string(ds.row_dims().size() + 1) +
                    " dimensions, expected a column of one value per row (file corrupted?)");
  return ds;
}

template <class Row, std::size_t N> Table open_table(const h5::Group& g, const Field<Row> (&fields)[N]) {
  Table t;
  for (const auto& f : fields) t.columns.push_back(open_column(g, f.name));
  t.on_disk = t.shortest();
  return t;
}

template <class Row, std::size_t N>
Table create_table(h5::Group& g, const Field<Row> (&fields)[N], hsize_t chunk) {
  Table t;
  for (const auto& f : fields)
    std::visit([&](auto m) {
      using F = std::remove_cvref_t<decltype(std::declval<Row&>().*m)>;
      t.columns.push_back(create_column<F>(g, f.name, f.units, {.row_dims = {}, .chunk_rows = chunk}));
    }, f.member);
  return t;
}

// Appends the buffered rows column by column and clears the buffer.
template <class Row, std::size_t N>
void write_rows(const Field<Row> (&fields)[N], Table& table, std::vector<Row>& rows) {
  if (rows.empty()) return;
  for (std::size_t i = 0; i < N; ++i)
    std::visit([&](auto m) {
      using F = std::remove_cvref_t<decltype(std::declval<Row&>().*m)>;
      std::vector<F> col(rows.size());
      for (std::size_t k = 0; k < rows.size(); ++k) col[k] = rows[k].*m;
      table.columns[i].append(std::span<const F>(col));
    }, fields[i].member);
  table.on_disk += rows.size();
  rows.clear();
}

template <class Row, std::size_t N>
std::vector<Row> read_rows(const Field<Row> (&fields)[N], const Table& table, std::vector<Row> rows = {}) {
  const std::uint64_t n = table.on_disk;
  rows.resize(n);
  try {
    for (std::size_t i = 0; i < N; ++i)
      std::visit([&](auto m) {
        using F = std::remove_cvref_t<decltype(std::declval<Row&>().*m)>;
        const std::vector<F> col = table.columns[i].read<F>(0, n);
        for (std::size_t k = 0; k < n; ++k) rows[k].*m = col[k];
      }, fields[i].member);
  } catch (const h5::ChecksumError& e) {
    rethrow_with_times(e, table.columns.front());
  }
  return rows;
}

// ---------------------------------------------------------------------- header and validation

// The units of the root's and /log/walls' attributes (docs/run-file.md, "Root attributes").
const std::pair<const char*, const char*> attribute_units[] = {
    {"format_version", "1"},  {"program_version", "text"},   {"config", "text"},
    {"geometry", "text"},     {"n_particles", "count"},      {"r_inner", kLength},
    {"r_outer", kLength},     {"height", kLength},           {"y_top", kLength},
    {"box", kLength},         {"top_omega", "rad/s"},        {"bottom_omega", "rad/s"},
    {"bottom_mode", "text"},  {"bottom_amplitude", kLength}, {"bottom_angular_frequency", "rad/s"},
    {"bottom_phase", "rad"},  {"wall_period", "s"},          {"t_start", "s"},
    {"t_end", "s"},           {"walls_logged", "text"},
};

// Every dataset has its units from its table; the attributes have theirs from attribute_units.
std::optional<std::string> run_file_units(const std::string&, const std::string& name, bool attribute) {
  if (attribute)
    for (const auto& [n, u] : attribute_units)
      if (name == n) return std::string(u);
  return std::nullopt;
}

void write_header(h5::Group& root, const RunHeader& h) {
  root.set_attr("format_version", run_file_format_version);
  root.set_attr("program_version", h.program_version.empty() ? std::string(SHEARCELL_VERSION) : h.program_version);
  root.set_attr("config", h.config);
  root.set_attr("geometry", h.geometry);
  root.set_attr("n_particles", h.n_particles);
  root.set_attr("r_inner", h.r_inner);
  root.set_attr("r_outer", h.r_outer);
  root.set_attr("height", h.height);
  root.set_attr("y_top", h.y_top);
  root.set_attr("box", std::span<const double>(h.box));
  root.set_attr("top_omega", h.top_omega);
  root.set_attr("bottom_omega", h.bottom_omega);
  root.set_attr("bottom_mode", h.bottom_mode);
  root.set_attr("bottom_amplitude", h.bottom_amplitude);
  root.set_attr("bottom_angular_frequency", h.bottom_angular_frequency);
  root.set_attr("bottom_phase", h.bottom_phase);
  root.set_attr("wall_period", h.wall_period);
  root.set_attr("t_start", h.t_start);
  root.set_attr("t_end", h.t_end);
}

RunHeader read_header(const h5::File& f) {
  const h5::Group& root = f.root();
  RunHeader h;
  h.program_version = root.attr_string("program_version");
  h.config = root.attr_string("config");
  h.geometry = root.attr_string("geometry");
  h.n_particles = root.attr_int("n_particles");
  h.r_inner = root.attr_double("r_inner");
  h.r_outer = root.attr_double("r_outer");
  h.height = root.attr_double("height");
  h.y_top = root.attr_double("y_top");
  const std::vector<double> box = root.attr_doubles("box");
  if (box.size() != 3) throw FileError(f.name() + ": attribute box has " + std::to_string(box.size()) + " values, expected 3");
  std::copy(box.begin(), box.end(), h.box.begin());
  h.top_omega = root.attr_double("top_omega");
  h.bottom_omega = root.attr_double("bottom_omega");
  h.bottom_mode = root.attr_string("bottom_mode");
  h.bottom_amplitude = root.attr_double("bottom_amplitude");
  h.bottom_angular_frequency = root.attr_double("bottom_angular_frequency");
  h.bottom_phase = root.attr_double("bottom_phase");
  h.wall_period = root.attr_double("wall_period");
  h.t_start = root.attr_double("t_start");
  h.t_end = root.attr_double("t_end");
  h.walls_logged = f.group("/log/walls").attr_string("walls_logged");
  return h;
}

void check_run_file(const h5::File& f) {
  const h5::Group& root = f.root();
  if (!root.has_attr("format_version"))
    throw FileError(f.name() + ": not a shearcell run file (no format_version attribute)");
  // Whether it is a run file at all comes before its version: a checkpoint has a format_version
  // too (2, above the run file's), and is not a run file from a newer program.
  for (const char* g : {"/log/walls", "/series", "/controller", "/profiles", "/snapshots", "/glued"})
    if (!f.exists(g)) throw FileError(f.name() + ": not a shearcell run file (no group " + std::string(g) + ")");
  const int v = root.attr_int("format_version");
  if (v > run_file_format_version)
    throw FileError(f.name() + ": run file format version " + std::to_string(v) +
                    " is newer than this program supports (" + std::to_string(run_file_format_version) + ")");
  if (v < 1)
    throw FileError(f.name() + ": run file format version " + std::to_string(v) + " is not one this program reads (" +
                    std::to_string(run_file_format_version) + ")");
}

// The opened datasets of a run file, shared by the writer and the reader.
struct Tables {
  Table walls, series, controller, windows, y_bins, r_bins, snapshots;  // snapshots: t, r, v, w
  int ybins = 0, rbins = 0, n_snapshot = 0;

  static Tables open(const h5::File& f) {
    Tables t;
    h5::Group walls = f.group("/log/walls");
    for (const auto& w : wall_fields) t.walls.columns.push_back(open_column(walls, w.name));
    t.walls.on_disk = t.walls.shortest();
    t.series = open_table(f.group("/series"), series_fields);
    t.controller = open_table(f.group("/controller"), controller_fields);
    h5::Group prof = f.group("/profiles");
    t.windows = open_table(prof, window_fields);
    for (auto [prefix, table, bins] : {std::tuple{"y_", &t.y_bins, &t.ybins}, std::tuple{"r_", &t.r_bins, &t.rbins}}) {
      if (!prof.has(std::string(prefix) + bin_fields[0].name)) continue;
      for (const auto& b : bin_fields) table->columns.push_back(prof.open_dataset(std::string(prefix) + b.name));
      table->on_disk = table->shortest();
      // Every dataset of a bin family holds one row of `bins` values per window.
      const auto& dims = table->columns.front().row_dims();
      for (const auto& c : table->columns)
        if (c.row_dims().size() != 1 || c.row_dims() != dims || dims[0] > std::numeric_limits<int>::max())
          throw FileError(c.where() + ": not one row of " + (dims.size() == 1 ? std::to_string(dims[0]) : "?") +
                          " bins per window like " + table->columns.front().path() + " (file corrupted?)");
      *bins = static_cast<int>(dims[0]);
    }
    h5::Group snap = f.group("/snapshots");
    t.snapshots.columns.push_back(open_column(snap, "t"));
    if (snap.has("r")) {
      for (const char* n : {"r", "v", "w"}) {
        t.snapshots.columns.push_back(snap.open_dataset(n));
        const auto& c = t.snapshots.columns.back();
        if (c.row_dims().size() != 2 || c.row_dims()[1] != 3 || c.row_dims() != t.snapshots.columns[1].row_dims() ||
            c.row_dims()[0] > static_cast<hsize_t>(std::numeric_limits<int>::max()))
          throw FileError(c.where() + ": not one [N][3] row per snapshot like /snapshots/r (file corrupted?)");
      }
      const auto& dims = t.snapshots.columns[1].row_dims();
      t.n_snapshot = dims.size() == 2 ? static_cast<int>(dims[0]) : 0;
    }
    t.snapshots.on_disk = t.snapshots.shortest();
    // Profile windows count as written only when all their datasets are.
    const std::uint64_t nwin = std::min({t.windows.on_disk, t.ybins ? t.y_bins.on_disk : t.windows.on_disk,
                                         t.rbins ? t.r_bins.on_disk : t.windows.on_disk});
    t.windows.on_disk = t.y_bins.on_disk = t.r_bins.on_disk = nwin;
    if (t.ybins == 0) t.y_bins.on_disk = 0;
    if (t.rbins == 0) t.r_bins.on_disk = 0;
    return t;
  }

  // Cuts every dataset of a table to the table's length, so appends stay aligned.
  void align() {
    for (Table* t : {&walls, &series, &controller, &windows, &y_bins, &r_bins, &snapshots}) t->truncate(t->on_disk);
  }

  RunLengths lengths() const {
    return {walls.on_disk, series.on_disk, controller.on_disk, windows.on_disk, snapshots.on_disk};
  }
};

}  // namespace

// ----------------------------------------------------------------------------- RunFileWriter

struct RunFileWriter::Impl {
  h5::File file;
  RunHeader header;
  Tables tables;
  WallColumns wall_buf;
  std::vector<SeriesRow> series_buf;
  std::vector<ControllerRow> controller_buf;
  std::vector<ProfileWindow> window_buf;

  // The chunk map (checkpoints/chunk_map.hpp): every chunked dataset, and the rows the map has
  // recorded chunks for.
  struct Mapped {
    const h5::Dataset* ds;
    ChunkMapDataset def;
    std::uint64_t rows = 0;
  };
  std::vector<Mapped> mapped;
  std::vector<h5::Dataset> fixed;  // written once: their chunks are mapped with the first record
  ChunkMapWriter map;
  bool map_needs_full = false;  // an existing map not yet matched to this file's tables

  explicit Impl(h5::File f) : file(std::move(f)) { wall_buf.reserve(kWallChunk); }

  // The datasets the map covers, in a fixed order (the schema); `rows` = what each holds now.
  void build_mapped() {
    mapped.clear();
    fixed.clear();
    const auto add = [&](const h5::Dataset& ds, ChunkTable table) {
      const std::uint64_t c = ds.chunk_rows();
      if (c == 0) return;  // contiguous (empty, or from an older build): nothing to map
      mapped.push_back({&ds, {ds.path(), c, table, table == ChunkTable::fixed ? ds.rows() : 0}, ds.rows()});
    };
    for (auto [table, kind] : {std::pair{&tables.walls, ChunkTable::walls}, std::pair{&tables.series, ChunkTable::series},
                               std::pair{&tables.controller, ChunkTable::controller},
                               std::pair{&tables.windows, ChunkTable::profiles},
                               std::pair{&tables.y_bins, ChunkTable::profiles},
                               std::pair{&tables.r_bins, ChunkTable::profiles},
                               std::pair{&tables.snapshots, ChunkTable::snapshots}})
      for (const h5::Dataset& ds : table->columns) add(ds, kind);
    for (const char* path : {"/profiles/y_edges", "/profiles/r_edges", "/snapshots/d", "/glued/x", "/glued/y", "/glued/z",
                             "/glued/d"})
      if (file.exists(path)) fixed.push_back(file.dataset(path));
    for (const h5::Dataset& ds : fixed) add(ds, ChunkTable::fixed);
  }

  std::vector<ChunkMapDataset> schema() const {
    std::vector<ChunkMapDataset> s;
    for (const Mapped& m : mapped) s.push_back(m.def);
    return s;
  }

  // Where the chunks written since the map's last record lie now (all: every chunk).
  std::vector<ChunkEntry> touched(bool all) {
    std::vector<ChunkEntry> out;
    for (std::size_t i = 0; i < mapped.size(); ++i) {
      Mapped& m = mapped[i];
      const std::uint64_t rows = m.ds->rows(), c = m.def.chunk_rows;
      const std::uint64_t from = all ? 0 : m.rows / c, to = rows == 0 ? 0 : (rows - 1) / c + 1;
      for (std::uint64_t k = from; k < to; ++k) {
        const h5::Dataset::ChunkLocation loc = m.ds->chunk_location(k);
        if (loc.size > 0) out.push_back({i, k, loc.address, loc.size, loc.filter_mask});
      }
      m.rows = rows;
    }
    return out;
  }

  // After a flush: the map records where this flush's chunks lie (before a checkpoint claims it).
  void record_flush() {
    if (map_needs_full) {
      map = ChunkMapWriter::create(chunk_map_path(file.name()), schema());
      map.append(lengths(), touched(true));
      map_needs_full = false;
    } else if (map.is_open()) {
      map.append(lengths(), touched(false));
    }
  }

  void write_walls() {
    if (wall_buf.empty()) return;
    for (std::size_t i = 0; i < std::size(wall_fields); ++i)
      std::visit([&](auto m) {
        const auto& col = wall_buf.*m;
        tables.walls.columns[i].append(std::span<const Elem<decltype(col)>>(col));
      }, wall_fields[i].member);
    tables.walls.on_disk += wall_buf.size();
    wall_buf.clear();
  }

  void write_windows() {
    if (window_buf.empty()) return;
    for (auto [table, bins, family] : {std::tuple{&tables.y_bins, tables.ybins, &ProfileWindow::y},
                                       std::tuple{&tables.r_bins, tables.rbins, &ProfileWindow::r}}) {
      if (bins == 0) continue;
      for (std::size_t i = 0; i < std::size(bin_fields); ++i) {
        std::vector<double> flat;
        flat.reserve(window_buf.size() * bins);
        for (const auto& w : window_buf) {
          const auto& v = (w.*family).*(bin_fields[i].member);
          flat.insert(flat.end(), v.begin(), v.end());
        }
        table->columns[i].append(std::span<const double>(flat));
      }
      table->on_disk += window_buf.size();
    }
    write_rows(window_fields, tables.windows, window_buf);
  }

  void write_buffers() {
    write_walls();
    write_rows(series_fields, tables.series, series_buf);
    write_rows(controller_fields, tables.controller, controller_buf);
    write_windows();
  }

  RunLengths lengths() const {
    RunLengths l = tables.lengths();
    l.walls += wall_buf.size();
    l.series += series_buf.size();
    l.controller += controller_buf.size();
    l.profiles += window_buf.size();
    return l;
  }
};

RunFileWriter::RunFileWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RunFileWriter::RunFileWriter(RunFileWriter&&) noexcept = default;
RunFileWriter& RunFileWriter::operator=(RunFileWriter&& o) noexcept {
  if (this != &o) {
    RunFileWriter previous(std::move(*this));  // its destructor writes what it buffered
    impl_ = std::move(o.impl_);
  }
  return *this;
}

RunFileWriter::~RunFileWriter() {
  if (!impl_) return;
  try {
    impl_->write_buffers();
    impl_->file.flush();
  } catch (const FileError&) {
    // A destructor cannot report; close() is the call that does.
  }
}

RunFileWriter RunFileWriter::create(const std::filesystem::path& path, const RunHeader& header,
                                    const RunLayout& layout) {
  auto impl = std::make_unique<Impl>(h5::File::create(path));
  h5::File& f = impl->file;
  h5::Group& root = f.root();
  impl->header = header;
  if (impl->header.program_version.empty()) impl->header.program_version = SHEARCELL_VERSION;
  write_header(root, impl->header);
  Tables& t = impl->tables;

  h5::Group walls = root.create_group("log").create_group("walls");
  walls.set_attr("walls_logged", header.walls_logged);
  for (const auto& w : wall_fields)
    std::visit([&](auto m) {
      using F = Elem<decltype(std::declval<WallColumns&>().*m)>;
      h5::DatasetOptions o{.row_dims = {}, .chunk_rows = kWallFileChunk, .compress = w.compress};
      // `wall` as an HDF5 enumeration of the walls' names (0 top ... 3 outer).
      if (std::string_view(w.name) == "wall") o.enum_labels.assign(wall_names.begin(), wall_names.end());
      t.walls.columns.push_back(create_column<F>(walls, w.name, w.units, o));
    }, w.member);

  h5::Group series = root.create_group("series");
  t.series = create_table(series, series_fields, kRowChunk);
  h5::Group controller = root.create_group("controller");
  t.controller = create_table(controller, controller_fields, kRowChunk);

  h5::Group prof = root.create_group("profiles");
  prof.write_dataset<double>("y_edges", layout.y_edges).set_attr("units", kLength);
  prof.write_dataset<double>("r_edges", layout.r_edges).set_attr("units", kLength);
  t.windows = create_table(prof, window_fields, kWindowChunk);
  t.ybins = layout.y_edges.size() >= 2 ? static_cast<int>(layout.y_edges.size() - 1) : 0;
  t.rbins = layout.r_edges.size() >= 2 ? static_cast<int>(layout.r_edges.size() - 1) : 0;
  for (auto [prefix, table, bins] : {std::tuple{"y_", &t.y_bins, t.ybins}, std::tuple{"r_", &t.r_bins, t.rbins}}) {
    if (bins == 0) continue;
    for (const auto& b : bin_fields)
      table->columns.push_back(create_column<double>(prof, (std::string(prefix) + b.name).c_str(), b.units,
                                                     {.row_dims = {hsize_t(bins)}, .chunk_rows = kWindowChunk}));
  }

  h5::Group snap = root.create_group("snapshots");
  t.snapshots.columns.push_back(create_column<double>(snap, "t", "s", {.row_dims = {}, .chunk_rows = 1024}));
  snap.write_dataset<double>("d", layout.diameters).set_attr("units", kLength);
  t.n_snapshot = static_cast<int>(layout.diameters.size());
  if (t.n_snapshot > 0)
    for (auto [name, units] : {std::pair{"r", kLength}, std::pair{"v", kVelocity}, std::pair{"w", "rad/s"}})
      t.snapshots.columns.push_back(
          create_column<double>(snap, name, units, {.row_dims = {hsize_t(t.n_snapshot), 3}, .chunk_rows = 1}));

  h5::Group glued = root.create_group("glued");
  const GluedParticles& g = layout.glued;
  if (g.y.size() != g.x.size() || g.z.size() != g.x.size() || g.d.size() != g.x.size())
    throw std::invalid_argument("RunLayout.glued: x, y, z and d must have the same length");
  for (auto [name, v] : {std::pair{"x", &g.x}, std::pair{"y", &g.y}, std::pair{"z", &g.z}, std::pair{"d", &g.d}})
    glued.write_dataset<double>(name, *v).set_attr("units", kLength);
  // Each table's time column is the dimension scale of its rows (h5py: ds.dims[0][0]).
  for (auto [table, scale] : {std::pair{&t.walls, &t.walls}, std::pair{&t.series, &t.series},
                              std::pair{&t.controller, &t.controller}, std::pair{&t.windows, &t.windows},
                              std::pair{&t.y_bins, &t.windows}, std::pair{&t.r_bins, &t.windows},
                              std::pair{&t.snapshots, &t.snapshots}}) {
    h5::Dataset& time = scale->columns.front();
    if (table == scale) time.make_scale(table == &t.windows ? "t_from" : "t");
    for (std::size_t k = table == scale ? 1 : 0; k < table->columns.size(); ++k) table->columns[k].attach_scale(time, 0);
  }
  h5units::describe_file(f, run_file_units);

  f.flush_and_sync();
  impl->build_mapped();
  impl->map_needs_full = true;
  impl->record_flush();
  return RunFileWriter(std::move(impl));
}

RunFileWriter RunFileWriter::open_append(const std::filesystem::path& path) {
  auto impl = std::make_unique<Impl>(h5::File::open_write(path));
  check_run_file(impl->file);
  impl->header = read_header(impl->file);
  impl->tables = Tables::open(impl->file);
  impl->tables.align();
  impl->build_mapped();
  impl->map_needs_full = true;  // until truncate_to finds the map's record of the checkpoint
  return RunFileWriter(std::move(impl));
}

namespace {
[[noreturn]] void closed() { throw std::logic_error("RunFileWriter used after close()"); }
}  // namespace

const RunHeader& RunFileWriter::header() const {
  if (!impl_) closed();
  return impl_->header;
}
int RunFileWriter::ybins() const { return impl_ ? impl_->tables.ybins : 0; }
int RunFileWriter::rbins() const { return impl_ ? impl_->tables.rbins : 0; }
int RunFileWriter::snapshot_particles() const { return impl_ ? impl_->tables.n_snapshot : 0; }

void RunFileWriter::append_wall(const WallRecord& record) {
  if (!impl_) closed();
  impl_->wall_buf.push_back(record);
  if (impl_->wall_buf.size() >= kWallChunk) impl_->write_walls();
}

void RunFileWriter::append_walls(const WallColumns& records) {
  if (!impl_) closed();
  for (std::size_t k = 0; k < records.size(); ++k) append_wall(records[k]);
}

void RunFileWriter::append_series(const SeriesRow& row) {
  if (!impl_) closed();
  impl_->series_buf.push_back(row);
  if (impl_->series_buf.size() >= kRowChunk) write_rows(series_fields, impl_->tables.series, impl_->series_buf);
}

void RunFileWriter::append_controller(const ControllerRow& row) {
  if (!impl_) closed();
  impl_->controller_buf.push_back(row);
  if (impl_->controller_buf.size() >= kRowChunk)
    write_rows(controller_fields, impl_->tables.controller, impl_->controller_buf);
}

void RunFileWriter::append_profile(const ProfileWindow& window) {
  if (!impl_) closed();
  const auto check = [&](const ProfileBins& b, int bins, const char* family) {
    for (const auto& f : bin_fields)
      if ((b.*(f.member)).size() != static_cast<std::size_t>(bins))
        throw std::invalid_argument(std::string("profile window ") + family + f.name + " has " +
                                    std::to_string((b.*(f.member)).size()) + " bins, the run file has " +
                                    std::to_string(bins));
  };
  check(window.y, impl_->tables.ybins, "y_");
  check(window.r, impl_->tables.rbins, "r_");
  impl_->window_buf.push_back(window);
  if (impl_->window_buf.size() >= kWindowChunk) impl_->write_windows();
}

void RunFileWriter::append_snapshot(double t, std::span<const double> r, std::span<const double> v,
                                    std::span<const double> w) {
  if (!impl_) closed();
  Table& s = impl_->tables.snapshots;
  const std::size_t n = 3 * static_cast<std::size_t>(impl_->tables.n_snapshot);
  for (auto [name, a] : {std::pair{"r", r}, std::pair{"v", v}, std::pair{"w", w}})
    if (a.size() != n)
      throw std::invalid_argument(std::string("snapshot ") + name + " has " + std::to_string(a.size()) +
                                  " values, the run file expects 3 x " + std::to_string(n / 3));
  // t last: a snapshot counts once its time is written (readers take the shortest dataset).
  if (n > 0) {
    s.columns[1].append(r);
    s.columns[2].append(v);
    s.columns[3].append(w);
  }
  s.columns[0].append(std::span<const double>(&t, 1));
  ++s.on_disk;
}

void RunFileWriter::set_t_end(double t_end) {
  if (!impl_) closed();
  impl_->file.root().set_attr("t_end", t_end);
  impl_->header.t_end = t_end;
}

RunLengths RunFileWriter::lengths() const {
  if (!impl_) closed();
  return impl_->lengths();
}

RunLengths RunFileWriter::flush() {
  if (!impl_) closed();
  impl_->write_buffers();
  impl_->file.flush_and_sync();
  impl_->record_flush();
  return impl_->lengths();
}

void RunFileWriter::truncate_to(const RunLengths& l) {
  if (!impl_) closed();
  Impl& m = *impl_;
  Tables& t = m.tables;
  // Every table is checked before anything is cut or dropped: a refused truncation leaves the
  // file, and what is buffered, as they were.
  const std::pair<Table*, std::uint64_t> cuts[] = {
      {&t.walls, l.walls},           {&t.series, l.series},
      {&t.controller, l.controller}, {&t.windows, l.profiles},
      {&t.y_bins, t.ybins ? l.profiles : 0}, {&t.r_bins, t.rbins ? l.profiles : 0},
      {&t.snapshots, l.snapshots}};
  for (const auto& [table, n] : cuts) table->check_holds(n);
  m.wall_buf.clear();
  m.series_buf.clear();
  m.controller_buf.clear();
  m.window_buf.clear();
  for (const auto& [table, n] : cuts) table->truncate(n);
  // The chunk map goes on from its record of these lengths (the checkpoint's flush); without one
  // (a map from an older build, or lost) it is written afresh at the next flush.
  m.map_needs_full = true;
  const std::filesystem::path mpath = chunk_map_path(m.file.name());
  if (const std::optional<ChunkMap> map = read_chunk_map(mpath)) {
    const std::vector<ChunkMapDataset> now = m.schema();
    const bool same = map->datasets.size() == now.size() &&
                      std::equal(now.begin(), now.end(), map->datasets.begin(), [](const auto& a, const auto& b) {
                        return a.path == b.path && a.chunk_rows == b.chunk_rows && a.table == b.table &&
                               a.fixed_rows == b.fixed_rows;
                      });
    for (auto f = map->flushes.rbegin(); same && f != map->flushes.rend(); ++f)
      if (f->lengths == l) {
        m.map = ChunkMapWriter::reopen(mpath, f->end);
        for (auto& mapped : m.mapped) mapped.rows = rows_of(mapped.def, l);
        m.map_needs_full = false;
        break;
      }
  }
}

void RunFileWriter::rename(const std::filesystem::path& to) {
  if (!impl_) closed();
  flush();
  const std::filesystem::path from = impl_->file.name();
  impl_->mapped.clear();
  impl_->fixed.clear();
  impl_->tables = Tables{};
  impl_->file.close();
  std::error_code ec;
  std::filesystem::rename(from, to, ec);
  if (ec) throw FileError("cannot rename " + from.string() + " to " + to.string() + ": " + ec.message());
  std::filesystem::rename(chunk_map_path(from), chunk_map_path(to), ec);
  impl_->map.renamed(chunk_map_path(to));
  h5::sync_path(to.parent_path().empty() ? std::filesystem::path(".") : to.parent_path());
  impl_->file = h5::File::open_write(to);
  impl_->tables = Tables::open(impl_->file);
  impl_->build_mapped();  // the same datasets, reopened; the map holds every row already
}

void RunFileWriter::close() {
  if (!impl_) return;
  flush();
  impl_->file.close();
  impl_.reset();
}

// ----------------------------------------------------------------------------- RunFileReader

struct RunFileReader::Impl {
  h5::File file;
  RunHeader header;
  Tables tables;
  explicit Impl(h5::File f) : file(std::move(f)) {}
};

RunFileReader::RunFileReader(const std::filesystem::path& path)
    : impl_(std::make_unique<Impl>(h5::File::open_read(path))) {
  check_run_file(impl_->file);
  impl_->header = read_header(impl_->file);
  impl_->tables = Tables::open(impl_->file);
}
RunFileReader::RunFileReader(const std::filesystem::path& path, Salvage)
    : impl_(std::make_unique<Impl>(h5::File::open_salvage(path))) {
  check_run_file(impl_->file);
  impl_->header = read_header(impl_->file);
  impl_->tables = Tables::open(impl_->file);
}

RunFileReader RunFileReader::salvage(const std::filesystem::path& path) { return RunFileReader(path, Salvage{}); }

void RunFileReader::restrict_to(const RunLengths& l) {
  Tables& t = impl_->tables;
  const std::pair<Table*, std::uint64_t> cuts[] = {
      {&t.walls, l.walls},           {&t.series, l.series},
      {&t.controller, l.controller}, {&t.windows, l.profiles},
      {&t.y_bins, t.ybins ? l.profiles : 0}, {&t.r_bins, t.rbins ? l.profiles : 0},
      {&t.snapshots, l.snapshots}};
  for (const auto& [table, n] : cuts) {
    if (n > table->on_disk)
      throw FileError(name() + ": holds " + std::to_string(table->on_disk) + " rows of a table, fewer than the " +
                      std::to_string(n) + " asked for");
  }
  for (const auto& [table, n] : cuts) table->on_disk = n;
}

RunFileReader::RunFileReader(RunFileReader&&) noexcept = default;
RunFileReader& RunFileReader::operator=(RunFileReader&&) noexcept = default;
RunFileReader::~RunFileReader() = default;

const std::string& RunFileReader::name() const { return impl_->file.name(); }
const RunHeader& RunFileReader::header() const { return impl_->header; }
RunLengths RunFileReader::lengths() const { return impl_->tables.lengths(); }
const h5::File& RunFileReader::file() const { return impl_->file; }
std::uint64_t RunFileReader::wall_count() const { return impl_->tables.walls.on_disk; }

WallColumns RunFileReader::read_walls(std::uint64_t i0, std::uint64_t i1) const {
  const std::uint64_t n = wall_count();
  if (i0 > i1 || i1 > n)
    throw FileError(name() + ": group /log/walls: cannot read records [" + std::to_string(i0) + ", " +
                    std::to_string(i1) + ") (the log has " + std::to_string(n) + ")");
  WallColumns out;
  out.first = i0;
  try {
    for (std::size_t i = 0; i < std::size(wall_fields); ++i)
      std::visit([&](auto m) {
        auto& col = out.*m;
        impl_->tables.walls.columns[i].check_read_size(i0, i1, sizeof(col[0]));
        col.resize(i1 - i0);
        impl_->tables.walls.columns[i].read_into(i0, i1, col.data());
      }, wall_fields[i].member);
  } catch (const h5::ChecksumError& e) {
    rethrow_with_times(e, impl_->tables.walls.columns.front());
  }
  return out;
}

std::uint64_t RunFileReader::wall_lower_bound(double time) const {
  const h5::Dataset& t = impl_->tables.walls.columns[0];
  std::uint64_t lo = 0, hi = wall_count();
  while (lo < hi) {
    const std::uint64_t mid = lo + (hi - lo) / 2;
    double v;
    t.read_into(mid, mid + 1, &v);
    if (v < time)
      lo = mid + 1;
    else
      hi = mid;
  }
  return lo;
}

WallLogCursor RunFileReader::walls(std::uint64_t chunk, std::uint64_t i0, std::uint64_t i1) const {
  i1 = std::min(i1, wall_count());
  i0 = std::min(i0, i1);
  return WallLogCursor(*this, i0, i1, std::max<std::uint64_t>(chunk, 1));
}

bool WallLogCursor::next(WallColumns& out) {
  if (pos_ >= end_) {
    out.clear();
    out.first = end_;
    return false;
  }
  const std::uint64_t i1 = std::min(end_, pos_ + chunk_);
  out = reader_->read_walls(pos_, i1);
  pos_ = i1;
  return true;
}

std::vector<SeriesRow> RunFileReader::series() const { return read_rows(series_fields, impl_->tables.series); }

std::vector<ControllerRow> RunFileReader::controller() const {
  return read_rows(controller_fields, impl_->tables.controller);
}

Profiles RunFileReader::profiles() const {
  const Tables& t = impl_->tables;
  Profiles p;
  h5::Group prof = impl_->file.group("/profiles");
  p.y_edges = prof.open_dataset("y_edges").read<double>();
  p.r_edges = prof.open_dataset("r_edges").read<double>();
  p.windows = read_rows(window_fields, t.windows);
  const std::uint64_t n = t.windows.on_disk;
  try {
    for (auto [table, bins, family] : {std::tuple{&t.y_bins, t.ybins, &ProfileWindow::y},
                                       std::tuple{&t.r_bins, t.rbins, &ProfileWindow::r}}) {
      if (bins == 0) continue;
      for (std::size_t i = 0; i < std::size(bin_fields); ++i) {
        const std::vector<double> flat = table->columns[i].read<double>(0, n);
        for (std::uint64_t k = 0; k < n; ++k)
          ((p.windows[k].*family).*(bin_fields[i].member)).assign(flat.begin() + k * bins, flat.begin() + (k + 1) * bins);
      }
    }
  } catch (const h5::ChecksumError& e) {
    rethrow_with_times(e, t.windows.columns.front());
  }
  return p;
}

std::vector<double> RunFileReader::snapshot_times() const {
  const Table& s = impl_->tables.snapshots;
  return s.columns[0].read<double>(0, s.on_disk);
}

std::vector<double> RunFileReader::snapshot_diameters() const {
  return impl_->file.dataset("/snapshots/d").read<double>();
}

Snapshot RunFileReader::snapshot(std::uint64_t k) const {
  const Table& s = impl_->tables.snapshots;
  if (k >= s.on_disk)
    throw FileError(name() + ": group /snapshots: no snapshot " + std::to_string(k) + " (the file has " +
                    std::to_string(s.on_disk) + ")");
  Snapshot out;
  try {
    s.columns[0].read_into(k, k + 1, &out.t);
    if (s.columns.size() == 4) {
      out.r = s.columns[1].read<double>(k, k + 1);
      out.v = s.columns[2].read<double>(k, k + 1);
      out.w = s.columns[3].read<double>(k, k + 1);
    }
  } catch (const h5::ChecksumError& e) {
    rethrow_with_times(e, s.columns.front());
  }
  return out;
}

GluedParticles RunFileReader::glued() const {
  h5::Group g = impl_->file.group("/glued");
  GluedParticles out;
  for (auto [name, v] : {std::pair{"x", &out.x}, std::pair{"y", &out.y}, std::pair{"z", &out.z}, std::pair{"d", &out.d}})
    *v = g.open_dataset(name).read<double>();
  return out;
}

template <class T> std::vector<T> RunFileReader::column(const std::string& path) const {
  return impl_->file.dataset(path).read<T>();
}

template std::vector<double> RunFileReader::column<double>(const std::string&) const;
template std::vector<std::int32_t> RunFileReader::column<std::int32_t>(const std::string&) const;
template std::vector<std::uint8_t> RunFileReader::column<std::uint8_t>(const std::string&) const;
template std::vector<std::int64_t> RunFileReader::column<std::int64_t>(const std::string&) const;
template std::vector<std::uint64_t> RunFileReader::column<std::uint64_t>(const std::string&) const;

}  // namespace shearcell
