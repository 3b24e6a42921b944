#pragma once
// The resolved run configuration (docs/config.md). Every key is documented, with unit, default and
// range, in the key table of config.cpp (printed by `shearcell keys`, mirrored in docs/config.md).
#include <array>
#include <cstdint>
#include <iosfwd>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "physics/cell_model.hpp"

namespace shearcell {

struct Config {
  struct Run {
    std::uint64_t seed = 1;
    double duration = 1.0;          // s (simulated)
    double start_time = 0.0;        // s: simulated time at which the run starts
    double checkpoint_every = 0.0;  // s simulated; 0 = only at the end and on signals
    double checkpoint_wall = 600.0; // s wall clock; 0 = off
    int checkpoint_keep = 3;        // K newest checkpoints kept
    double root_tolerance = 1e-12;  // <d>: contact-time tolerance of the earliest-root finder
    double tc = 0.0;                // s: TC model contact time (Luding & McNamara 1998); 0 = off
    bool operator==(const Run&) const = default;
  } run;

  struct Cell {
    Geometry geometry = Geometry::couette;
    double r_inner = 8.0;   // <d>
    double r_outer = 12.0;  // <d>
    double nu = 0.40;       // solid volume fraction of the free particles
    double height = 0.0;    // <d>; 0 = from nu (H = V_free / (nu pi (Ro^2 - Ri^2)))
    std::array<double, 3> box{0.0, 0.0, 0.0};  // <d>, periodic only; zeros = cube from nu
    bool operator==(const Cell&) const = default;
  } cell;

  struct Particles {
    int n = 2000;
    double d_min = 0.9;       // <d>
    double d_max = 1.1;       // <d>
    double temperature = 100.0;  // <d>^2/s^2: initial <v^2>/3 (per component)
    Material material{0.6, 0.5, 0.35, 100.0};
    bool operator==(const Particles&) const = default;
  } particles;

  struct Top {
    double omega = 10.0;  // rad/s, about +y
    int glued = 0;        // number of glued particles on the top wall
    Material material{0.1, 0.9, 0.35, 100.0};
    bool operator==(const Top&) const = default;
  } top;

  struct Bottom {
    BottomMode mode = BottomMode::fixed;
    double amplitude = 1.0;           // <d>
    double angular_frequency = 230.0; // rad/s
    double phase = 0.0;               // rad
    double stress = 222.0;            // rho_s <d>^2/s^2: target sigma-bar
    double tolerance = 20.0;          // rho_s <d>^2/s^2: dead band delta-sigma
    double dtau = 0.0;                // s; 0 = T_w/25
    double vmax = 0.0;                // <d>/s; 0 = <d>/dtau/1000
    double omega = 0.0;               // rad/s, about +y
    Material material{0.1, 0.9, 0.35, 100.0};
    bool operator==(const Bottom&) const = default;
  } bottom;

  Material inner{0.9, 0.1, 0.35, 100.0};
  Material outer{0.9, 0.1, 0.35, 100.0};

  struct Output {
    std::array<bool, 4> log_walls{true, true, true, true};  // indexed by WallId
    double series_dt = 0.0;       // s; 0 = T_w/10
    double profile_window = 0.5;  // s
    double profile_dt = 0.0;      // s; 0 = T_w/10
    int ybins = 10;
    int rbins = 4;
    double snapshot_dt = 0.0;     // s; 0 = off
    double status_wall = 0.0;     // wall-clock s between status lines; 0 = 30 off a terminal, 1 on one
    bool operator==(const Output&) const = default;
  } output;

  // The initial state (docs/model.md): packed from the seed, or another run's (engine/app/initial_from_run.hpp).
  struct Init {
    std::string from;   // a run directory (its newest usable checkpoint), a checkpoint file or a
                        // run file (its snapshot `snapshot`); empty = a new packing
    int snapshot = -1;  // the run file's snapshot index; -1 = the last
    bool operator==(const Init&) const = default;
  } init;

  // Derived quantities.
  double wall_period() const;  // T_w = 2 pi / bottom.angular_frequency
  // The scene's characteristic speeds (docs/reliability.md, "Numerical range"): in the Couette cell the top and
  // bottom walls' surface speeds |Omega| R_o, the oscillating bottom's A omega, the
  // stress-controlled bottom's bottom.vmax; everywhere the initial thermal speed sqrt(3 T). In
  // long double, so that a product beyond the doubles still shows its size in a message.
  struct Speed {
    std::string what;  // e.g. "top-wall speed |Omega| R_o"
    std::string key, other_key;  // the keys it comes from (other_key may be empty)
    long double value = 0.0L;         // <d>/s
    long double acceleration = 0.0L;  // <d>/s^2 the engine's root searches bound: A omega^2, Omega^2 R_o
  };
  std::vector<Speed> speeds() const;
  // The fastest of speeds() (<d>/s); 0 when nothing moves.
  double fastest_speed() const;
  // The latest time a run may reach: sample and controller times are k dt with a whole k, exact
  // in a double up to 2^52 intervals of the shortest of series_dt, profile_dt, snapshot_dt (when
  // on) and, with a stress-controlled bottom, bottom.dtau; and contact times round to ulp(t),
  // which at the fastest speed V must place contacts within 1e-9 <d>: t < 2^(k + 53) with
  // k = floor(log2(1e-9 / V)) (numerical_range::precise_until; 2^16 s at V = 120 <d>/s).
  double latest_time() const;
  // Which of the two bounds latest_time() is, in words, for messages.
  std::string latest_time_reason() const;

  // Field by field (exact doubles): what the to_ini round trip and restart checks compare.
  bool operator==(const Config&) const = default;
};

// Parse an INI file (empty path: defaults only) plus `section.key=value` overrides, validate every
// value, and fill the derived defaults. Throws InputError naming key, value and allowed range;
// FileError when the file or one of its includes cannot be read. Syntax: docs/config.md.
// With `files`, the files read are appended to it: ini_path as given, then each include as
// opened (its directory joined to the include line's name), in the order read.
Config load_config(const std::string& ini_path, const std::vector<std::string>& overrides,
                   std::vector<std::string>* files = nullptr);
// The same for INI text held in memory; `include = ...` lines resolve relative to include_dir
// (empty: the current directory).
Config parse_config_text(const std::string& ini_text, const std::vector<std::string>& overrides,
                         const std::string& include_dir = "");

// The resolved configuration as INI text that load_config reads back to an equal Config.
std::string to_ini(const Config& config);
// The keys and values to_ini writes (every key but the side.* aliases), in table order, each
// value as written there (`shearcell config --json`).
std::vector<std::pair<std::string, std::string>> config_values(const Config& config);

// The key table: name, unit, default, range, description (for `shearcell keys` and docs).
struct KeyInfo {
  std::string name, unit, default_value, range, description;
};
const std::vector<KeyInfo>& config_keys();
void print_keys(std::ostream& os);           // aligned plain-text table
void print_keys_markdown(std::ostream& os);  // the same table in Markdown (docs/config.md)

}  // namespace shearcell
