#pragma once
// The run file DIR/run.h5 (schema: docs/run-file.md, format version 1): a writer that buffers
// appends and flushes them in whole chunks, and a validating reader with a bounded-memory
// chunked iterator over the wall log.
#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "physics/bottom_motion.hpp"
#include "physics/profile_accumulator.hpp"

namespace shearcell {

namespace h5 {
class File;
}

inline constexpr int run_file_format_version = 1;

// Root attributes (and the /log/walls attribute walls_logged). format_version is implicit.
struct RunHeader {
  std::string program_version;  // empty = this program's version when written
  std::string config;           // the resolved configuration as INI text
  std::string geometry = "couette";
  int n_particles = 0;
  double r_inner = 0, r_outer = 0;  // <d>
  double height = 0, y_top = 0;     // <d>
  std::array<double, 3> box{0.0, 0.0, 0.0};  // <d>
  double top_omega = 0, bottom_omega = 0;    // rad/s
  std::string bottom_mode = "fixed";
  double bottom_amplitude = 0;          // <d>
  double bottom_angular_frequency = 0;  // rad/s
  double bottom_phase = 0;              // rad
  double wall_period = 0;               // s
  double t_start = 0, t_end = 0;        // s
  std::string walls_logged = "top,bottom,inner,outer";
  bool operator==(const RunHeader&) const = default;
};

struct GluedParticles {
  std::vector<double> x, y, z, d;  // centres at t = 0 and diameters, <d>
  bool operator==(const GluedParticles&) const = default;
};

// The fixed-size parts of a run file, set when it is created.
struct RunLayout {
  std::vector<double> y_edges;    // ybins + 1 profile bin edges along y (<d>); fewer than 2 = no y bins
  std::vector<double> r_edges;    // rbins + 1 radial shell edges (<d>); fewer than 2 = no shells
  std::vector<double> diameters;  // /snapshots/d: every particle's diameter (<d>), N values
  GluedParticles glued;
};

// One particle-wall or particle-glued collision (/log/walls).
struct WallRecord {
  double t;             // s
  std::uint8_t wall;    // 0 top, 1 bottom, 2 inner, 3 outer
  std::uint8_t glued;   // 1 if with a glued particle
  std::int32_t pid;     // free particle id
  double d;             // <d>
  double x, y, z;       // contact point, <d>
  double jx, jy, jz;    // impulse on the particle, rho_s <d>^4/s
  double vb;            // bottom-wall velocity, <d>/s
  bool operator==(const WallRecord&) const = default;
};

// A run of consecutive wall-log records, stored column by column as in the file.
struct WallColumns {
  std::uint64_t first = 0;  // index of the first record in the log
  std::vector<double> t;
  std::vector<std::uint8_t> wall, glued;
  std::vector<std::int32_t> pid;
  std::vector<double> d, x, y, z, jx, jy, jz, vb;

  std::size_t size() const { return t.size(); }
  bool empty() const { return t.empty(); }
  WallRecord operator[](std::size_t i) const {
    return {t[i], wall[i], glued[i], pid[i], d[i], x[i], y[i], z[i], jx[i], jy[i], jz[i], vb[i]};
  }
  void push_back(const WallRecord& r);
  void clear();
  void reserve(std::size_t n);
};

// One /series row (units in docs/run-file.md).
struct SeriesRow {
  double t = 0;
  double ke_trans = 0, ke_rot = 0, scaled_energy = 0, Ly = 0;
  double work_top = 0, work_bottom = 0, work_inner = 0, work_outer = 0, work_glued = 0;
  double dissipated_pp = 0;
  double torque_top = 0, torque_bottom = 0, torque_inner = 0, torque_outer = 0, torque_glued = 0;
  std::int64_t events = 0, collisions_pp = 0, collisions_wall = 0;
  double yb = 0;
  bool operator==(const SeriesRow&) const = default;
};

// One /controller row: ControllerRow (physics/bottom_motion.hpp, with the wall height it gives).

// Per-bin means of one profile family (y bins or radial shells) over one window.
struct ProfileBins {
  std::vector<double> nu, vtheta, vtheta_scaled, d, count;
  bool operator==(const ProfileBins&) const = default;
};

struct ProfileWindow {
  double t_from = 0, t_to = 0;  // s
  std::int64_t n_samples = 0;
  ProfileBins y, r;  // sizes ybins and rbins
  bool operator==(const ProfileWindow&) const = default;
};

struct Profiles {
  std::vector<double> y_edges, r_edges;
  std::vector<ProfileWindow> windows;
};

// One window's means (the profile accumulator's, online or re-binned) as /profiles stores them.
ProfileWindow profile_window(const ProfileWindowMeans& means);

// One snapshot, all particles: r, v, w flattened as [N][3].
struct Snapshot {
  double t = 0;
  std::vector<double> r, v, w;
};

// Length of every growing table; all datasets of a table have the same length.
struct RunLengths {
  std::uint64_t walls = 0, series = 0, controller = 0, profiles = 0, snapshots = 0;
  bool operator==(const RunLengths&) const = default;
};

class RunFileWriter {
 public:
  // A new run file (an existing one is replaced).
  static RunFileWriter create(const std::filesystem::path& path, const RunHeader& header, const RunLayout& layout);
  // An existing run file, to go on appending (after truncate_to() on resume). A table whose
  // datasets differ in length (a writer killed mid-flush) is cut to its shortest dataset.
  static RunFileWriter open_append(const std::filesystem::path& path);

  RunFileWriter(RunFileWriter&&) noexcept;
  RunFileWriter& operator=(RunFileWriter&&) noexcept;
  // Writes what is still buffered; errors are lost here, so call close() to see them.
  ~RunFileWriter();

  const RunHeader& header() const;
  int ybins() const;
  int rbins() const;
  int snapshot_particles() const;

  void append_wall(const WallRecord& record);
  void append_walls(const WallColumns& records);
  void append_series(const SeriesRow& row);
  void append_controller(const ControllerRow& row);
  void append_profile(const ProfileWindow& window);  // bins must match the layout
  // r, v, w: 3N values each, [particle][xyz].
  void append_snapshot(double t, std::span<const double> r, std::span<const double> v, std::span<const double> w);
  // The root attribute t_end: simulated time up to which every table is complete.
  void set_t_end(double t_end);

  // Lengths including records still buffered.
  RunLengths lengths() const;
  // Writes every buffered record, flushes HDF5 and fsyncs the file; returns lengths(). After it
  // returns, the file on disk holds exactly lengths() — what a checkpoint records.
  RunLengths flush();
  // Shrinks every table to `lengths` (dropping buffered records too); FileError if the file is
  // shorter than that (a run file older than the checkpoint).
  void truncate_to(const RunLengths& lengths);
  // flush(), close, rename the file to `to` and open it again (the file's flush journal,
  // FILE.journal, follows its name). A kill at any moment leaves one of the two names.
  void rename(const std::filesystem::path& to);
  // flush(), then close the file.
  void close();

 private:
  struct Impl;
  explicit RunFileWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

class RunFileReader;

// Walks the wall log in chunks of at most `chunk` records: bounded memory for any log length.
// The reader it came from must outlive it.
class WallLogCursor {
 public:
  // Fills `out` with the next chunk (out.first = its first index); false when none is left.
  bool next(WallColumns& out);
  std::uint64_t position() const { return pos_; }
  std::uint64_t end() const { return end_; }

 private:
  friend class RunFileReader;
  WallLogCursor(const RunFileReader& reader, std::uint64_t i0, std::uint64_t i1, std::uint64_t chunk)
      : reader_(&reader), pos_(i0), end_(i1), chunk_(chunk) {}
  const RunFileReader* reader_;
  std::uint64_t pos_, end_, chunk_;
};

class RunFileReader {
 public:
  // Opens and validates: FileError (one line) when the file is missing, not HDF5, truncated,
  // not a shearcell run file, or of a format version this program does not read.
  explicit RunFileReader(const std::filesystem::path& path);
  // A damaged run file, for shearcell repair: opened even when cut short at its end
  // (h5::File::open_salvage); what cannot be read fails when it is read.
  static RunFileReader salvage(const std::filesystem::path& path);
  RunFileReader(RunFileReader&&) noexcept;
  RunFileReader& operator=(RunFileReader&&) noexcept;
  ~RunFileReader();

  const std::string& name() const;
  const RunHeader& header() const;
  // Lengths on disk; a table whose datasets differ in length (a writer killed mid-append)
  // counts its shortest dataset.
  RunLengths lengths() const;
  const h5::File& file() const;
  // From now on the tables end at `lengths` (each no longer than on disk): every read stays below.
  void restrict_to(const RunLengths& lengths);

  std::uint64_t wall_count() const;
  WallColumns read_walls(std::uint64_t i0, std::uint64_t i1) const;
  WallColumns read_walls() const { return read_walls(0, wall_count()); }
  // The first record index with t >= time (wall_count() if none): the log is sorted by t.
  std::uint64_t wall_lower_bound(double time) const;
  WallLogCursor walls(std::uint64_t chunk = std::uint64_t{1} << 20, std::uint64_t i0 = 0,
                      std::uint64_t i1 = std::numeric_limits<std::uint64_t>::max()) const;

  std::vector<SeriesRow> series() const;
  std::vector<ControllerRow> controller() const;
  Profiles profiles() const;
  std::vector<double> snapshot_times() const;
  std::vector<double> snapshot_diameters() const;
  Snapshot snapshot(std::uint64_t k) const;
  GluedParticles glued() const;

  // Any numeric dataset, whole and flattened, e.g. column<double>("/series/ke_trans").
  template <class T> std::vector<T> column(const std::string& path) const;

 private:
  struct Salvage {};
  RunFileReader(const std::filesystem::path& path, Salvage);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace shearcell
