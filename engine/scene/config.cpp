// The run configuration: INI reading (Boost.Program_options), includes, --set overrides,
// validation with one-line errors, derived defaults, the key table and the INI writer.
#include "engine/scene/config.hpp"

#include <algorithm>
#include <array>
#include <boost/program_options/options_description.hpp>
#include <boost/program_options/parsers.hpp>
#include <boost/program_options/value_semantic.hpp>
#include <charconv>
#include <cmath>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <ostream>
#include <sstream>
#include <type_traits>

#include "core/error.hpp"
#include "core/numerical_range.hpp"
#include "core/text.hpp"
#include "core/units.hpp"

namespace shearcell {

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace {

constexpr std::array<std::string_view, 10> section_names{"run",  "cell",  "particles", "top",    "bottom",
                                                         "side", "inner", "outer",     "output", "init"};

}  // namespace

double Config::wall_period() const { return 2.0 * units::pi / bottom.angular_frequency; }

namespace {
double counted_until(const Config& c) {
  double dt = std::min(c.output.series_dt, c.output.profile_dt);
  if (c.output.snapshot_dt > 0.0) dt = std::min(dt, c.output.snapshot_dt);
  if (c.bottom.mode == BottomMode::stress) dt = std::min(dt, c.bottom.dtau);
  return std::ldexp(dt, 52);
}
}  // namespace

double Config::latest_time() const {
  return std::min(counted_until(*this), numerical_range::precise_until(fastest_speed()));
}

std::string Config::latest_time_reason() const {
  if (counted_until(*this) <= numerical_range::precise_until(fastest_speed()))
    return "2^52 of its shortest sampling interval";
  char text[128];
  std::snprintf(text, sizeof text, "where ulp(t) times its fastest speed, %.3g <d>/s, exceeds the 1e-9 <d> contacts are kept to",
                fastest_speed());
  return text;
}

std::vector<Config::Speed> Config::speeds() const {
  using L = long double;
  std::vector<Speed> v;
  if (cell.geometry == Geometry::couette) {
    const L ro = cell.r_outer;
    v.push_back({"top-wall speed |Omega| R_o", "top.omega", "cell.r_outer", std::abs(L(top.omega)) * ro,
                 top.glued > 0 ? L(top.omega) * L(top.omega) * ro : 0.0L});
    v.push_back({"bottom-wall speed |Omega| R_o", "bottom.omega", "cell.r_outer", std::abs(L(bottom.omega)) * ro, 0.0L});
    if (bottom.mode == BottomMode::oscillating) {
      const L a = bottom.amplitude, w = bottom.angular_frequency;
      v.push_back({"oscillating-bottom speed A omega", "bottom.angular_frequency", "bottom.amplitude", a * w, a * w * w});
    }
    if (bottom.mode == BottomMode::stress) v.push_back({"stress-wall speed", "bottom.vmax", "bottom.dtau", bottom.vmax, 0.0L});
  }
  v.push_back({"initial thermal speed sqrt(3 T)", "particles.temperature", "", std::sqrt(3.0L * particles.temperature), 0.0L});
  return v;
}

double Config::fastest_speed() const {
  long double fastest = 0.0L;
  for (const Speed& s : speeds()) fastest = std::max(fastest, s.value);
  return static_cast<double>(fastest);
}

namespace {

// ---------------------------------------------------------------------------------------------
// Text helpers

std::string_view trim(std::string_view s) {
  constexpr std::string_view ws = " \t\r\n";  // the set Boost's INI parser trims
  const auto b = s.find_first_not_of(ws);
  if (b == std::string_view::npos) return {};
  return s.substr(b, s.find_last_not_of(ws) - b + 1);
}

std::vector<std::string_view> split(std::string_view s, char sep) {
  std::vector<std::string_view> parts;
  for (std::size_t start = 0;;) {
    const auto end = s.find(sep, start);
    parts.push_back(trim(s.substr(start, end - start)));
    if (end == std::string_view::npos) return parts;
    start = end + 1;
  }
}

template <std::size_t N>
std::string join(const std::array<std::string_view, N>& names, std::string_view sep) {
  std::string s;
  for (std::string_view n : names) s += (s.empty() ? "" : std::string(sep)) + std::string(n);
  return s;
}

// Shortest decimal that reads back to the same double (guaranteed by std::to_chars): as exact as
// %.17g, and the resolved configuration stays readable (0.4, not 0.40000000000000002).
std::string format_double(double x) {
  std::array<char, 32> buf;
  const auto result = std::to_chars(buf.data(), buf.data() + buf.size(), x);
  return std::string(buf.data(), result.ptr);
}

// Derived limits in messages: 3.3, not 3.3000000000000003.
std::string format_short(double x) {
  std::array<char, 32> buf;
  std::snprintf(buf.data(), buf.size(), "%.10g", x);
  return buf.data();
}

// The whole string as a number, or nothing; non-finite doubles (nan, inf, 1e999) are refused.
template <class T>
std::optional<T> parse_number(std::string_view s) {
  if (s.size() > 1 && s[0] == '+' && s[1] != '+' && s[1] != '-') s.remove_prefix(1);
  T x{};
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), x);
  if (ec != std::errc{} || end != s.data() + s.size()) return std::nullopt;
  if constexpr (std::is_floating_point_v<T>) {
    if (!std::isfinite(x)) return std::nullopt;
  }
  return x;
}

// A user's value in a message: escaped and cut (core/text.hpp), '' when empty.
std::string show(std::string_view value) { return shown(value); }

// Where a setting came from, appended to messages: " [recipes/gb.ini]", " [--set]". Origins are
// already shown (file names through show()).
std::string where(const std::string& origin) { return origin.empty() ? "" : " [" + origin + "]"; }

std::string unit_note(std::string_view unit) {
  constexpr std::array<std::string_view, 5> not_physical{"1", "count", "enum", "list", "-"};
  if (unit.empty() || std::find(not_physical.begin(), not_physical.end(), unit) != not_physical.end())
    return "";
  return " (in " + std::string(unit) + ")";
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

// The candidate nearest to `name` if it is near enough to be a plausible typo.
template <class Names>
std::optional<std::string> closest(std::string_view name, const Names& candidates) {
  std::optional<std::string> best;
  std::size_t best_distance = std::max<std::size_t>(2, name.size() / 3) + 1;
  for (const auto& c : candidates) {
    const std::size_t d = edit_distance(name, c);
    if (d < best_distance) best = std::string(c), best_distance = d;
  }
  return best;
}

// ---------------------------------------------------------------------------------------------
// Value ranges and the key table

// A bad value: the reason ("must be >= 0"); the caller adds key, value, unit and origin.
struct BadValue {
  std::string reason;
};

struct Range {
  enum Bound { none, open, closed };
  Bound lo_kind = none;
  double lo = 0.0;
  Bound hi_kind = none;
  double hi = 0.0;

  bool unbounded() const { return lo_kind == none && hi_kind == none; }
  bool contains(double x) const {
    return !((lo_kind == closed && x < lo) || (lo_kind == open && x <= lo) || (hi_kind == closed && x > hi) ||
             (hi_kind == open && x >= hi));
  }
  std::string text() const {
    if (unbounded()) return "any finite value";
    if (hi_kind == none) return (lo_kind == open ? "> " : ">= ") + format_double(lo);
    if (lo_kind == none) return (hi_kind == open ? "< " : "<= ") + format_double(hi);
    return std::string("in ") + (lo_kind == open ? "(" : "[") + format_double(lo) + ", " + format_double(hi) +
           (hi_kind == open ? ")" : "]");
  }
};

constexpr Range any_value{};
constexpr Range positive{Range::open, 0.0};
constexpr Range non_negative{Range::closed, 0.0};

double parse_real(std::string_view v, const Range& r) {
  const auto x = parse_number<double>(v);
  if (!x) throw BadValue{r.unbounded() ? "must be a finite number" : "must be a finite number " + r.text()};
  if (!r.contains(*x)) throw BadValue{"must be " + r.text()};
  return *x;
}

int parse_int(std::string_view v, const Range& r) {
  Range full = r;  // the message states the int limit too, so it is right for huge values
  if (full.hi_kind == Range::none) full.hi_kind = Range::closed, full.hi = std::numeric_limits<int>::max();
  const auto x = parse_number<long long>(v);
  if (!x || !full.contains(static_cast<double>(*x))) throw BadValue{"must be an integer " + full.text()};
  return static_cast<int>(*x);
}

struct KeyDef {
  std::string name, unit, range, description;
  std::function<void(Config&, std::string_view)> set;  // parses and checks; throws BadValue
  std::function<std::string(const Config&)> get;       // the value as the INI writes it
  bool written = true;  // side.* are aliases: to_ini writes inner.* and outer.* instead
};

template <class T>
using Field = T& (*)(Config&);

// Accessors hand out a mutable reference; reading through it leaves the Config untouched.
template <class T>
const T& read(Field<T> field, const Config& c) {
  return field(const_cast<Config&>(c));
}

#define SHEARCELL_FIELD(member) \
  [](Config & c) -> auto& { return c.member; }

KeyDef real_key(std::string name, std::string unit, Range range, std::string description,
                Field<double> field) {
  return {std::move(name),
          std::move(unit),
          range.text(),
          std::move(description),
          [=](Config& c, std::string_view v) { field(c) = parse_real(v, range); },
          [=](const Config& c) { return format_double(read(field, c)); }};
}

KeyDef int_key(std::string name, std::string unit, Range range, std::string description, Field<int> field) {
  return {std::move(name),
          std::move(unit),
          "integer " + range.text(),
          std::move(description),
          [=](Config& c, std::string_view v) { field(c) = parse_int(v, range); },
          [=](const Config& c) { return std::to_string(read(field, c)); }};
}

template <class E, std::size_t N>
KeyDef enum_key(std::string name, std::string description, Field<E> field,
                const std::array<std::string_view, N>& names) {
  return {std::move(name),
          "enum",
          join(names, " | "),
          std::move(description),
          [=](Config& c, std::string_view v) {
            const auto it = std::find(names.begin(), names.end(), v);
            if (it == names.end()) throw BadValue{"must be one of " + join(names, ", ")};
            field(c) = static_cast<E>(it - names.begin());
          },
          [=](const Config& c) { return std::string(names[static_cast<int>(read(field, c))]); }};
}

KeyDef seed_key() {
  return {"run.seed",
          "-",
          "integer in [0, 2^64-1]",
          "seed of all randomness in the run (initial state, glued particles); same seed, same run",
          [](Config& c, std::string_view v) {
            const auto x = parse_number<std::uint64_t>(v);
            if (!x) throw BadValue{"must be an integer in [0, 18446744073709551615]"};
            c.run.seed = *x;
          },
          [](const Config& c) { return std::to_string(c.run.seed); }};
}

KeyDef box_key() {
  const std::string reason = "must be Lx,Ly,Lz (three lengths > 0) or 0 for a cube sized from cell.nu";
  return {"cell.box",
          "<d>",
          "Lx,Ly,Lz or 0",
          "periodic box lengths (each > 3 particles.d_max, for the cell lists); 0 = a cube sized from "
          "cell.nu",
          [=](Config& c, std::string_view v) {
            if (v.empty() || parse_number<double>(v) == 0.0) {
              c.cell.box = {0.0, 0.0, 0.0};
              return;
            }
            const auto parts = split(v, ',');
            if (parts.size() != 3) throw BadValue{reason};
            std::array<double, 3> box{};
            for (std::size_t i = 0; i < 3; ++i) {
              const auto x = parse_number<double>(parts[i]);
              if (!x || *x <= 0.0) throw BadValue{reason};
              box[i] = *x;
            }
            c.cell.box = box;
          },
          [](const Config& c) {
            const auto& b = c.cell.box;
            if (b == std::array<double, 3>{0.0, 0.0, 0.0}) return std::string("0");
            return format_double(b[0]) + "," + format_double(b[1]) + "," + format_double(b[2]);
          }};
}

KeyDef log_walls_key() {
  return {"output.log_walls",
          "list",
          "all | none | subset of top,bottom,inner,outer",
          "walls whose collisions are written to /log/walls (glued-particle contacts count as top)",
          [](Config& c, std::string_view v) {
            const BadValue bad{"must be all, none or a comma list of " + join(wall_names, ", ")};
            if (v == "all") {
              c.output.log_walls = {true, true, true, true};
              return;
            }
            if (v == "none") {
              c.output.log_walls = {false, false, false, false};
              return;
            }
            std::array<bool, 4> on{};
            for (std::string_view item : split(v, ',')) {
              const auto it = std::find(wall_names.begin(), wall_names.end(), item);
              if (it == wall_names.end()) throw bad;
              on[it - wall_names.begin()] = true;
            }
            c.output.log_walls = on;
          },
          [](const Config& c) {
            const auto& on = c.output.log_walls;
            if (std::all_of(on.begin(), on.end(), [](bool b) { return b; })) return std::string("all");
            if (std::none_of(on.begin(), on.end(), [](bool b) { return b; })) return std::string("none");
            std::string list;
            for (std::size_t i = 0; i < on.size(); ++i)
              if (on[i]) list += (list.empty() ? "" : ",") + std::string(wall_names[i]);
            return list;
          }};
}

// The four material keys of one section; side.* writes into both side walls.
void add_material_keys(std::vector<KeyDef>& keys, const std::string& section, const std::string& surface,
                       std::vector<Field<Material>> targets, bool written) {
  struct Property {
    const char* key;
    const char* unit;
    Range range;
    const char* what;
    double Material::*member;
  };
  const std::array<Property, 4> properties{{
      {"epsilon",
       "1",
       {Range::closed, 0.0, Range::closed, 1.0},
       "normal restitution eps (reached for |v_n| >= v0)",
       &Material::epsilon},
      {"mu", "1", non_negative, "Coulomb friction coefficient", &Material::mu},
      {"beta0",
       "1",
       {Range::closed, -1.0, Range::closed, 1.0},
       "tangential restitution when rolling",
       &Material::beta0},
      {"v0", "<d>/s", positive, "velocity scale of e(v_n) = 1 - B |v_n|^(3/4) below v0", &Material::v0},
  }};
  for (const Property& p : properties) {
    KeyDef k{section + "." + p.key, p.unit, p.range.text(), std::string(p.what) + ", " + surface, {}, {}};
    k.set = [targets, p](Config& c, std::string_view v) {
      const double x = parse_real(v, p.range);
      for (Field<Material> target : targets) target(c).*(p.member) = x;
    };
    k.get = [target = targets.front(), p](const Config& c) {
      return format_double(read(target, c).*(p.member));
    };
    k.written = written;
    keys.push_back(std::move(k));
  }
}

// In application order: side.* precede inner.* and outer.* so that those override it.
std::vector<KeyDef> make_key_defs() {
  std::vector<KeyDef> k;
  k.push_back(seed_key());
  k.push_back(real_key("run.duration", "s", positive, "simulated time to run, from run.start_time",
                       SHEARCELL_FIELD(run.duration)));
  k.push_back(real_key("run.start_time", "s", non_negative, "simulated time at which the run starts",
                       SHEARCELL_FIELD(run.start_time)));
  k.push_back(real_key("run.checkpoint_every", "s", non_negative,
                       "simulated time between checkpoints; 0 = only at the end and on SIGINT/SIGTERM",
                       SHEARCELL_FIELD(run.checkpoint_every)));
  k.push_back(real_key("run.checkpoint_wall", "s", non_negative,
                       "wall-clock time between checkpoints; 0 = off", SHEARCELL_FIELD(run.checkpoint_wall)));
  k.push_back(int_key("run.checkpoint_keep", "count", {Range::closed, 1.0},
                      "number of newest checkpoints kept", SHEARCELL_FIELD(run.checkpoint_keep)));
  k.push_back(real_key("run.root_tolerance", "<d>", {Range::closed, 1e-15, Range::closed, 1e-3},
                       "tolerance of the earliest-root finder for contact times (oscillating wall, glued "
                       "particles)",
                       SHEARCELL_FIELD(run.root_tolerance)));
  k.push_back(real_key("run.tc", "s", non_negative,
                       "TC model (Luding & McNamara 1998): no dissipation within tc of a previous contact; "
                       "0 = off",
                       SHEARCELL_FIELD(run.tc)));

  k.push_back(enum_key<Geometry>("cell.geometry",
                                 "couette: annulus between two cylinders, closed by top and bottom walls; "
                                 "periodic: cuboid periodic in x, y, z, without walls",
                                 SHEARCELL_FIELD(cell.geometry), geometry_names));
  k.push_back(
      real_key("cell.r_inner", "<d>", positive, "inner cylinder radius R_i", SHEARCELL_FIELD(cell.r_inner)));
  k.push_back(
      real_key("cell.r_outer", "<d>", positive, "outer cylinder radius R_o", SHEARCELL_FIELD(cell.r_outer)));
  k.back().range = "> cell.r_inner + particles.d_max";
  k.push_back(real_key("cell.nu", "1", {Range::open, 0.0, Range::open, 0.74},
                       "solid volume fraction of the free particles (sizes the height or the periodic box)",
                       SHEARCELL_FIELD(cell.nu)));
  k.push_back(
      real_key("cell.height", "<d>", non_negative,
               "cell height H at rest (bottom wall at y = 0, top at y = H); 0 = from cell.nu: "
               "H = V_free / (nu pi (R_o^2 - R_i^2)); an oscillating bottom needs H > particles.d_max + "
               "bottom.amplitude, and the particles must fit above y = bottom.amplitude (docs/walls.md)",
               SHEARCELL_FIELD(cell.height)));
  k.back().range = "0 or > particles.d_max";
  k.push_back(box_key());

  k.push_back(int_key("particles.n", "count", {Range::closed, 1.0}, "number of free particles N (`shearcell run` needs >= 2)",
                      SHEARCELL_FIELD(particles.n)));
  // At least the contact resolution: a smaller sphere cannot be resolved at all, and its mass,
  // moment of inertia and spin jumps (~1/d) leave the doubles' range as d -> 0.
  k.push_back(real_key("particles.d_min", "<d>", {Range::closed, numerical_range::contact_resolution},
                       "smallest diameter; diameters are uniform in [d_min, d_max] (equal: monodisperse), "
                       "whose mean should be 1",
                       SHEARCELL_FIELD(particles.d_min)));
  k.push_back(
      real_key("particles.d_max", "<d>", positive, "largest diameter", SHEARCELL_FIELD(particles.d_max)));
  k.back().range = ">= particles.d_min";
  k.push_back(real_key("particles.temperature", "<d>^2/s^2", non_negative,
                       "initial granular temperature <v^2>/3 per component (zero mean velocity)",
                       SHEARCELL_FIELD(particles.temperature)));
  add_material_keys(k, "particles", "particle-particle and particle-glued contacts",
                    {SHEARCELL_FIELD(particles.material)}, true);

  k.push_back(real_key("top.omega", "rad/s", any_value, "angular velocity Omega_top of the top wall about +y",
                       SHEARCELL_FIELD(top.omega)));
  k.push_back(int_key("top.glued", "count", {Range::closed, 0.0},
                      "particles glued on the top wall (30% area fraction: 100 in the typical cell, 250 in "
                      "the wide one); couette only",
                      SHEARCELL_FIELD(top.glued)));
  add_material_keys(k, "top", "top wall", {SHEARCELL_FIELD(top.material)}, true);

  k.push_back(enum_key<BottomMode>("bottom.mode",
                                   "fixed; oscillating: y_b = A sin(omega t + phase); stress: constant "
                                   "pressure control (docs/model.md); couette only",
                                   SHEARCELL_FIELD(bottom.mode), bottom_mode_names));
  k.push_back(real_key("bottom.amplitude", "<d>", non_negative, "oscillation amplitude A",
                       SHEARCELL_FIELD(bottom.amplitude)));
  k.push_back(real_key("bottom.angular_frequency", "rad/s", positive,
                       "oscillation angular frequency omega; sets T_w = 2 pi / omega, the unit of the "
                       "derived intervals",
                       SHEARCELL_FIELD(bottom.angular_frequency)));
  k.push_back(real_key("bottom.phase", "rad", any_value, "oscillation phase", SHEARCELL_FIELD(bottom.phase)));
  k.push_back(real_key("bottom.stress", "rho_s <d>^2/s^2", positive,
                       "target normal stress sigma-bar of the stress-controlled wall",
                       SHEARCELL_FIELD(bottom.stress)));
  k.push_back(real_key("bottom.tolerance", "rho_s <d>^2/s^2", non_negative,
                       "dead band delta-sigma: the wall stays put while |sigma - sigma-bar| <= delta-sigma/2",
                       SHEARCELL_FIELD(bottom.tolerance)));
  k.push_back(real_key("bottom.dtau", "s", non_negative,
                       "control interval of the stress-controlled wall; 0 = T_w/25",
                       SHEARCELL_FIELD(bottom.dtau)));
  k.push_back(real_key("bottom.vmax", "<d>/s", non_negative,
                       "speed of the stress-controlled wall; 0 = <d>/dtau/1000",
                       SHEARCELL_FIELD(bottom.vmax)));
  k.push_back(real_key("bottom.omega", "rad/s", any_value,
                       "angular velocity Omega_bottom of the bottom wall about +y",
                       SHEARCELL_FIELD(bottom.omega)));
  add_material_keys(k, "bottom", "bottom wall", {SHEARCELL_FIELD(bottom.material)}, true);

  add_material_keys(k, "side", "both side walls (inner.* and outer.* override it)",
                    {SHEARCELL_FIELD(inner), SHEARCELL_FIELD(outer)}, false);
  add_material_keys(k, "inner", "inner cylinder", {SHEARCELL_FIELD(inner)}, true);
  add_material_keys(k, "outer", "outer cylinder", {SHEARCELL_FIELD(outer)}, true);

  k.push_back(log_walls_key());
  k.push_back(real_key("output.series_dt", "s", non_negative, "interval of the /series samples; 0 = T_w/10",
                       SHEARCELL_FIELD(output.series_dt)));
  k.push_back(real_key("output.profile_window", "s", positive, "averaging window t_p of one /profiles row",
                       SHEARCELL_FIELD(output.profile_window)));
  k.push_back(real_key("output.profile_dt", "s", non_negative,
                       "sampling interval of the profiles within a window; 0 = T_w/10",
                       SHEARCELL_FIELD(output.profile_dt)));
  k.back().range = ">= 0 and <= output.profile_window";
  k.push_back(int_key("output.ybins", "count", {Range::closed, 1.0, Range::closed, 10000.0},
                      "number of y bins N_s of the profiles", SHEARCELL_FIELD(output.ybins)));
  k.push_back(int_key("output.rbins", "count", {Range::closed, 1.0, Range::closed, 10000.0},
                      "number of radial shells of the profiles", SHEARCELL_FIELD(output.rbins)));
  k.push_back(real_key("output.snapshot_dt", "s", non_negative,
                       "interval of the full-state /snapshots; 0 = off",
                       SHEARCELL_FIELD(output.snapshot_dt)));
  k.push_back(real_key("output.status_wall", "s", non_negative,
                       "wall-clock time between status lines (stderr and DIR/run.log); 0 = 30 s when stderr "
                       "is not a terminal, 1 s on one (run.log: every 30 s); never changes the trajectory",
                       SHEARCELL_FIELD(output.status_wall)));

  k.push_back({"init.from",
               "path",
               "empty or a run directory, checkpoint file or run file",
               "start from another run's state instead of a new packing: a run directory (its newest "
               "usable checkpoint), a checkpoint file (DIR/checkpoints/ckpt-K.h5) or a run file (its "
               "snapshot init.snapshot); its particles (positions, velocities, spins, diameters) at that "
               "time, compressed or stretched in y to this cell's height (docs/config.md)",
               [](Config& c, std::string_view v) { c.init.from = std::string(v); },
               [](const Config& c) { return c.init.from; }});
  k.push_back(int_key("init.snapshot", "index", {Range::closed, -1.0},
                      "the snapshot of an init.from run file to start from; -1 = the last",
                      SHEARCELL_FIELD(init.snapshot)));
  return k;
}

#undef SHEARCELL_FIELD

const std::vector<KeyDef>& key_defs() {
  static const std::vector<KeyDef> defs = make_key_defs();
  return defs;
}

const KeyDef* find_key(std::string_view name) {
  for (const KeyDef& k : key_defs())
    if (k.name == name) return &k;
  return nullptr;
}

// ---------------------------------------------------------------------------------------------
// Messages for names that do not exist

std::string sections_hint(std::string_view section) {
  std::string hint;
  if (const auto near = closest(section, section_names)) hint = "did you mean [" + *near + "]? ";
  return hint + "sections: " + join(section_names, ", ");
}

std::string unknown_key_message(std::string_view key, std::string_view value, const std::string& origin) {
  const std::string head = "unknown key " + show(key) + " = " + show(value) + where(origin) + ": ";
  const auto dot = key.find('.');
  if (dot == std::string_view::npos) {
    std::vector<std::string> full;
    for (const KeyDef& k : key_defs())
      if (k.name.substr(k.name.find('.') + 1) == key) full.push_back(k.name);
    std::string hint = "keys are written section.key";
    for (std::size_t i = 0; i < full.size(); ++i) hint += (i == 0 ? "; did you mean " : " or ") + full[i];
    return head + hint + (full.empty() ? "" : "?");
  }
  const std::string_view section = key.substr(0, dot);
  if (std::find(section_names.begin(), section_names.end(), section) == section_names.end())
    return head + "no section [" + show(section) + "]; " + sections_hint(section);
  std::vector<std::string> names;
  std::string valid;
  for (const KeyDef& k : key_defs()) {
    names.push_back(k.name);
    if (k.name.compare(0, section.size() + 1, std::string(section) + ".") == 0)
      valid += (valid.empty() ? "" : ", ") + k.name.substr(section.size() + 1);
  }
  std::string hint;
  if (const auto near = closest(key, names)) hint = "did you mean " + *near + "? ";
  return head + hint + "keys of [" + std::string(section) + "]: " + valid;
}

// ---------------------------------------------------------------------------------------------
// Reading: files (with includes), then --set overrides, into one map of raw strings

struct Setting {
  std::string value;
  std::string origin;  // file (as shown), "--set", or empty for in-memory text
};
using Settings = std::map<std::string, Setting>;

const po::options_description& registered_options() {
  // Every key as a plain string: the conversion and its error message are ours, not Boost's.
  static const po::options_description desc = [] {
    po::options_description d("shearcell configuration");
    for (const KeyDef& k : key_defs())
      d.add_options()(k.name.c_str(), po::value<std::string>(), k.description.c_str());
    return d;
  }();
  return desc;
}

class Reader {
 public:
  explicit Reader(Settings& out, std::vector<std::string>* files = nullptr) : out_(out), files_(files) {}

  void read_file(const fs::path& path, const std::string& label) {
    const std::string name = show(label);
    std::error_code ec;
    const fs::path canonical = fs::weakly_canonical(path, ec);
    const fs::path id = ec ? path : canonical;
    for (std::size_t i = 0; i < open_.size(); ++i) {
      if (open_[i].first != id) continue;
      std::string chain;
      for (std::size_t j = i; j < open_.size(); ++j) chain += show(open_[j].second) + " -> ";
      throw InputError("include cycle: " + chain + name);
    }
    if (!fs::exists(path, ec)) throw FileError("cannot read config file " + name + ": no such file");
    if (fs::is_directory(path, ec)) throw FileError("cannot read config file " + name + ": it is a directory");
    // A device (include = /dev/zero, a terminal) would be read forever or block; pipes, as in
    // `shearcell run <(...)`, are fine.
    if (fs::is_character_file(path, ec) || fs::is_block_file(path, ec))
      throw FileError("cannot read config file " + name + ": it is a device, not a file");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw FileError("cannot read config file " + name + ": " + std::strerror(errno));
    std::ostringstream text;
    text << in.rdbuf();
    if (!in) throw FileError("cannot read config file " + name);
    if (files_) files_->push_back(path.string());
    open_.emplace_back(id, label);
    read_text(text.str(), label, path.parent_path());
    open_.pop_back();
  }

  // Checks the structure line by line (for messages with line numbers, and to take out the
  // include lines), then lets Boost extract the key/value pairs.
  void read_text(const std::string& text, const std::string& label, const fs::path& dir) {
    const std::string file = label.empty() ? "" : show(label);
    const auto line_at = [&](int number) { return (file.empty() ? "line " : file + ":") + std::to_string(number); };
    // Refused like any byte the parser does not understand, but named: most editors hide it.
    if (text.compare(0, 3, "\xEF\xBB\xBF") == 0)
      throw InputError(line_at(1) +
                       ": starts with a UTF-8 byte-order mark (\\xEF\\xBB\\xBF); save the file without it");
    // Binary data (an HDF5 file given as CONFIG): say so rather than echo the bytes.
    int text_line = 1;
    for (const char c : text) {
      if (c == '\n') ++text_line;
      if ((static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\r' && c != '\n') || c == 0x7f) {
        char code[8];
        std::snprintf(code, sizeof code, "0x%02x", static_cast<unsigned>(static_cast<unsigned char>(c)));
        throw InputError(line_at(text_line) + ": not a text file (control character " + code +
                         "); expected an INI configuration");
      }
    }
    std::istringstream in(text);
    std::string line, for_boost;
    std::vector<std::string> includes;
    bool in_section = false, body = false;
    for (int number = 1; std::getline(in, line); ++number) {
      const std::string at = line_at(number);
      std::string_view s = line;
      s = trim(s.substr(0, s.find('#')));  // '#' starts a comment, as for Boost
      if (!s.empty() && s.front() == '[') {
        const std::string_view section = s.back() == ']' ? s.substr(1, s.size() - 2) : std::string_view{};
        if (s.back() != ']' || section.empty())
          throw InputError(at + ": malformed section header " + shown_quoted(s) + ": expected [section]");
        if (std::find(section_names.begin(), section_names.end(), section) == section_names.end())
          throw InputError(at + ": unknown section [" + show(section) + "]: " + sections_hint(section));
        in_section = body = true;
      } else if (!s.empty()) {
        const auto eq = s.find('=');
        const std::string_view name =
            eq == std::string_view::npos ? std::string_view{} : trim(s.substr(0, eq));
        if (name.empty())
          throw InputError(at + ": malformed line " + shown_quoted(s) +
                           ": expected [section], key = value, or a # comment");
        const std::string_view value = trim(s.substr(eq + 1));
        if (name == "include") {
          if (body)
            throw InputError("include = " + show(value) + " [" + at +
                             "]: includes must come before any section or key");
          if (value.empty()) throw InputError(at + ": include = '': expected a file name");
          includes.emplace_back(value);
          for_boost += '\n';  // Boost does not see includes; the line count stays the same
          continue;
        }
        if (!in_section) throw InputError(unknown_key_message(name, value, at));
        body = true;
      }
      for_boost += line + '\n';
    }

    // Included files first, so that this file's keys override theirs.
    for (const std::string& include : includes) {
      const fs::path path = (dir / include).lexically_normal();
      read_file(path, path.string());
    }

    Settings own;
    try {
      std::istringstream boost_in(for_boost);
      const auto parsed = po::parse_config_file(boost_in, registered_options(), /*allow_unregistered=*/true);
      for (const po::option& o : parsed.options) {
        const std::string value = o.value.empty() ? std::string() : o.value.front();
        if (o.unregistered) throw InputError(unknown_key_message(o.string_key, value, file));
        const auto [it, fresh] = own.emplace(o.string_key, Setting{value, file});
        if (!fresh)
          throw InputError(o.string_key + " = " + show(value) + where(file) + ": duplicate key (already set to " +
                           show(it->second.value) + " in the same file)");
      }
    } catch (const po::error& e) {
      throw InputError((file.empty() ? std::string("config") : file) + ": " + e.what());
    }
    for (auto& [key, setting] : own) out_[key] = std::move(setting);
  }

 private:
  Settings& out_;
  std::vector<std::string>* files_;  // the files read, if asked (load_config)
  std::vector<std::pair<fs::path, std::string>> open_;  // files being read: (identity, label)
};

void read_overrides(const std::vector<std::string>& overrides, Settings& out) {
  for (const std::string& o : overrides) {
    const auto eq = o.find('=');
    if (eq == std::string::npos) throw InputError("--set " + show(o) + ": expected section.key=value");
    const std::string key(trim(std::string_view(o).substr(0, eq)));
    const std::string value(trim(std::string_view(o).substr(eq + 1)));
    if (!find_key(key)) throw InputError(unknown_key_message(key, value, "--set"));
    out[key] = Setting{value, "--set"};  // a later --set of the same key wins, as on any command line
  }
}

// ---------------------------------------------------------------------------------------------
// Building the Config: per-key values, derived defaults, cross-key checks

class Checker {
 public:
  explicit Checker(const Settings& settings) : settings_(settings) {}

  // The value as the user wrote it, or else the resolved one.
  std::string value_of(const std::string& key, const std::string& resolved) const {
    const auto it = settings_.find(key);
    return it != settings_.end() ? show(it->second.value) : resolved;
  }

  [[noreturn]] void fail(const std::string& key, const std::string& value, const std::string& reason,
                         std::string_view unit) const {
    const auto it = settings_.find(key);
    throw InputError(key + " = " + value + ": " + reason + unit_note(unit) +
                     where(it == settings_.end() ? "" : it->second.origin));
  }

  bool is_set(const std::string& key) const { return settings_.count(key) != 0; }

 private:
  const Settings& settings_;
};

// Which of the keys whose 0 means "derived" were derived (resolve_derived).
struct Derived {
  bool dtau, vmax, series_dt, profile_dt;
};

Derived resolve_derived(Config& c) {
  const double tw = c.wall_period();
  const Derived d{c.bottom.dtau == 0.0, c.bottom.vmax == 0.0, c.output.series_dt == 0.0, c.output.profile_dt == 0.0};
  if (d.dtau) c.bottom.dtau = tw / 25.0;
  if (d.vmax) c.bottom.vmax = units::mean_diameter / c.bottom.dtau / 1000.0;
  if (d.series_dt) c.output.series_dt = tw / 10.0;
  if (d.profile_dt) c.output.profile_dt = tw / 10.0;
  return d;
}

// Derived values in messages, also beyond the doubles (long double): 1.2e309.
std::string format_derived(long double x) {
  std::array<char, 32> buf;
  std::snprintf(buf.data(), buf.size(), "%.3Lg", x);
  return buf.data();
}

std::string article(const std::string& noun) { return std::string("aeiou").find(noun[0]) != std::string::npos ? "an " : "a "; }

// A time 2^k s as "65536 s (2^16)".
std::string power_of_two(double t) {
  int e = 0;
  std::frexp(t, &e);
  std::array<char, 32> buf;
  std::snprintf(buf.data(), buf.size(), "%.6g", t);
  return std::string(buf.data()) + " s (2^" + std::to_string(e - 1) + ")";
}

// The key a derived speed is blamed on: its own key, or the other one when only that was given.
const std::string& speed_key(const Config::Speed& s, const Checker& chk) {
  return !s.other_key.empty() && chk.is_set(s.other_key) && !chk.is_set(s.key) ? s.other_key : s.key;
}

[[noreturn]] void fail_key(const Config& c, const std::string& key, const std::string& reason, const Checker& chk) {
  const KeyDef* k = find_key(key);
  chk.fail(key, chk.value_of(key, k->get(c)), reason, k->unit);
}

// The scene's speeds must stay where the engine's arithmetic holds (a top.omega of 1e308 gave
// NaN impulses, and with glued particles an infinite curvature bound in the root search), and the
// run's end where contact times still resolve to 1e-9 <d> at the fastest of them: a contact is
// placed to ulp(t) V (docs/reliability.md, "Numerical range": measured up to t = 1e10 s).
void check_speeds(const Config& c, const Checker& chk) {
  namespace nr = numerical_range;
  const std::vector<Config::Speed> speeds = c.speeds();
  for (const Config::Speed& s : speeds) {
    const std::string& key = speed_key(s, chk);
    if (!(s.value <= nr::max_speed))
      fail_key(c, key,
               "gives " + article(s.what) + s.what + " = " + format_derived(s.value) +
                   " <d>/s, more than the 1e100 <d>/s the engine's arithmetic holds (it squares speeds; "
                   "docs/reliability.md, Numerical range)",
               chk);
    if (!(s.acceleration <= nr::max_acceleration))
      fail_key(c, key,
               "gives " + article(s.what) + s.what + " = " + format_derived(s.value) + " <d>/s with an acceleration of " +
                   format_derived(s.acceleration) +
                   " <d>/s^2, more than the 1e200 <d>/s^2 the root searches' bounds hold (docs/reliability.md, "
                   "Numerical range)",
               chk);
  }
  const double end = c.run.start_time + c.run.duration;
  const double v = c.fastest_speed();
  const double until = nr::precise_until(v);
  if (end < until) return;
  const Config::Speed& fastest = *std::max_element(
      speeds.begin(), speeds.end(), [](const Config::Speed& a, const Config::Speed& b) { return a.value < b.value; });
  const double u = nr::ulp(end);
  const std::string place = "ulp(t) V = " + format_derived(static_cast<long double>(u) * v) +
                            " <d>, more than the 1e-9 <d> the engine keeps contacts to (docs/reliability.md, Numerical range)";
  const bool time_given = chk.is_set("run.start_time") || chk.is_set("run.duration");
  if (!time_given && (chk.is_set(fastest.key) || (!fastest.other_key.empty() && chk.is_set(fastest.other_key))))
    fail_key(c, speed_key(fastest, chk),
             "gives " + article(fastest.what) + fastest.what + " = " + format_derived(v) + " <d>/s, at which the run's end t = " +
                 format_derived(end) + " s (ulp(t) = " + format_derived(u) + " s) places contacts only to " + place +
                 ": at this speed a run must end before " + power_of_two(until),
             chk);
  const std::string key = c.run.start_time >= c.run.duration ? "run.start_time" : "run.duration";
  fail_key(c, key,
           "the run ends at t = " + format_derived(end) + " s, where times resolve to ulp(t) = " + format_derived(u) +
               " s; at the scene's fastest speed V = " + format_derived(v) + " <d>/s (its " + fastest.what + ", " +
               fastest.key + ") contacts are placed only to " + place + ": the run must end before " +
               power_of_two(until) + " at this speed",
           chk);
}

// The derived values must be usable numbers, and a run must be able to count its sampling
// intervals: a frequency near the largest double gives a period whose intervals fall below the
// smallest normal double (or to 0) and a bottom.vmax of inf, which the configuration could not
// even write back; a run counts sample (and controller) times as k dt with a whole k, exact only
// up to 2^52 intervals (Config::latest_time). A message names the key the value came from, or the
// key itself when it was given.
void check_derived(const Config& c, const Derived& derived, const Checker& chk) {
  const bool stress = c.bottom.mode == BottomMode::stress;
  const struct {
    const char* key;
    const char* unit;
    double value;
    bool was_derived;
    bool counted;  // an interval the run counts in whole numbers
    const char* derivation;
    const char* source;  // the key a derived value comes from
    double source_value;
    const char* source_unit;
  } values[] = {
      {"bottom.dtau", "s", c.bottom.dtau, derived.dtau, stress, "T_w/25", "bottom.angular_frequency",
       c.bottom.angular_frequency, "rad/s"},
      {"bottom.vmax", "<d>/s", c.bottom.vmax, derived.vmax, false, "<d>/(1000 bottom.dtau)",
       derived.dtau ? "bottom.angular_frequency" : "bottom.dtau", derived.dtau ? c.bottom.angular_frequency : c.bottom.dtau,
       derived.dtau ? "rad/s" : "s"},
      {"output.series_dt", "s", c.output.series_dt, derived.series_dt, true, "T_w/10", "bottom.angular_frequency",
       c.bottom.angular_frequency, "rad/s"},
      {"output.profile_dt", "s", c.output.profile_dt, derived.profile_dt, true, "T_w/10", "bottom.angular_frequency",
       c.bottom.angular_frequency, "rad/s"},
      {"output.snapshot_dt", "s", c.output.snapshot_dt, false, c.output.snapshot_dt > 0.0, "", "", 0.0, ""},
  };
  const double end = c.run.start_time + c.run.duration;
  for (const auto& v : values) {
    std::string problem;
    if (v.value == 0.0 && std::string_view(v.key) == "output.snapshot_dt")
      continue;  // snapshots off
    if (!(std::isfinite(v.value) && v.value >= std::numeric_limits<double>::min()))
      problem = "not a usable value (below the smallest normal double, 2.2e-308, or not finite)";
    else if (v.counted && !(end <= std::ldexp(v.value, 52)))
      problem = "too short for run.start_time + run.duration = " + format_short(end) + " s (more than 2^52 intervals)";
    else
      continue;
    if (!v.was_derived) chk.fail(v.key, chk.value_of(v.key, format_double(v.value)), problem, v.unit);
    chk.fail(v.source, chk.value_of(v.source, format_double(v.source_value)),
             std::string("gives ") + v.key + " = " + format_short(v.value) + " (" + v.derivation + "), " + problem +
                 ": choose another " + v.source + " or set " + v.key,
             v.source_unit);
  }
  check_speeds(c, chk);
}

void check_cross(const Config& c, const Checker& chk) {
  const double d_max = c.particles.d_max;
  const std::string d_max_text = format_short(d_max);
  if (c.particles.d_min > d_max)
    chk.fail("particles.d_min", chk.value_of("particles.d_min", format_double(c.particles.d_min)),
             "must be <= particles.d_max = " + d_max_text, "<d>");
  if (!(c.cell.r_outer - c.cell.r_inner > d_max))
    chk.fail("cell.r_outer", chk.value_of("cell.r_outer", format_double(c.cell.r_outer)),
             "must be > cell.r_inner + particles.d_max = " + format_short(c.cell.r_inner + d_max), "<d>");
  if (c.cell.height > 0.0) {
    // The gap must hold a particle even when an oscillating bottom is at its highest.
    const bool oscillating = c.bottom.mode == BottomMode::oscillating;
    const double min_height = d_max + (oscillating ? c.bottom.amplitude : 0.0);
    if (!(c.cell.height > min_height))
      chk.fail("cell.height", chk.value_of("cell.height", format_double(c.cell.height)),
               "must be 0 (from cell.nu) or > particles.d_max" +
                   std::string(oscillating ? " + bottom.amplitude" : "") + " = " + format_short(min_height),
               "<d>");
  }
  for (double length : c.cell.box) {
    if (length != 0.0 && !(length > 3.0 * d_max))
      chk.fail("cell.box", chk.value_of("cell.box", format_double(length)),
               "each length must be > 3 particles.d_max = " + format_short(3.0 * d_max), "<d>");
  }
  if (c.cell.geometry == Geometry::periodic) {
    // A periodic scene has no walls: wall settings would be silently ignored.
    if (c.top.glued != 0)
      chk.fail("top.glued", chk.value_of("top.glued", std::to_string(c.top.glued)),
               "must be 0 when cell.geometry = periodic (no walls)", "count");
    if (c.bottom.mode != BottomMode::fixed)
      chk.fail("bottom.mode", chk.value_of("bottom.mode", std::string(bottom_mode_name(c.bottom.mode))),
               "must be fixed when cell.geometry = periodic (no walls)", "enum");
  }
  // A volume given outright (a periodic box, a couette height) must hold the particles: even at
  // their smallest diameter they may not fill more than the densest sphere packing, pi/sqrt(18).
  // (Without this check the packer would shrink its lattice and relax for minutes before failing.)
  const bool periodic_box = c.cell.geometry == Geometry::periodic && c.cell.box[0] > 0.0;
  const bool couette_height = c.cell.geometry == Geometry::couette && c.cell.height > 0.0;
  if (periodic_box || couette_height) {
    const double volume = periodic_box ? c.cell.box[0] * c.cell.box[1] * c.cell.box[2]
                                       : units::annulus_area(c.cell.r_inner, c.cell.r_outer) * c.cell.height;
    const double d = c.particles.d_min;
    const double fraction = units::spheres_volume(static_cast<double>(c.particles.n), d * d * d) / volume;
    char filled[32];
    std::snprintf(filled, sizeof filled, "%.3g", fraction);
    if (fraction > units::pi / std::sqrt(18.0))
      chk.fail("particles.n", chk.value_of("particles.n", std::to_string(c.particles.n)),
               "infeasible packing: the particles would fill " + std::string(filled) + " of the " +
                   (periodic_box ? "box (cell.box)" : "cell (cell.height)") +
                   ", more than the densest sphere packing (0.74)",
               "count");
  }
  if (c.output.profile_dt > c.output.profile_window) {
    if (chk.is_set("output.profile_dt") || !chk.is_set("output.profile_window"))
      chk.fail("output.profile_dt",
               chk.value_of("output.profile_dt", format_short(c.output.profile_dt) + " (T_w/10)"),
               "must be <= output.profile_window = " + format_short(c.output.profile_window), "s");
    chk.fail("output.profile_window",
             chk.value_of("output.profile_window", format_double(c.output.profile_window)),
             "must be >= output.profile_dt = " + format_short(c.output.profile_dt) + " (T_w/10)", "s");
  }
}

Config build(const Settings& settings) {
  Config c;
  for (const KeyDef& k : key_defs()) {  // table order: side.* before inner.* / outer.*
    const auto it = settings.find(k.name);
    if (it == settings.end()) continue;
    try {
      k.set(c, it->second.value);
    } catch (const BadValue& bad) {
      throw InputError(k.name + " = " + show(it->second.value) + ": " + bad.reason + unit_note(k.unit) +
                       where(it->second.origin));
    }
  }
  const Derived derived = resolve_derived(c);
  const Checker chk(settings);
  check_derived(c, derived, chk);
  check_cross(c, chk);
  return c;
}

std::string markdown_cell(std::string_view s, bool code) {
  std::string out;
  for (char ch : s) {
    if (ch == '|')
      out += "\\|";  // GitHub tables need the pipe escaped, even inside code spans
    else if (!code && (ch == '<' || ch == '*'))
      out += std::string("\\") + ch;
    else
      out += ch;
  }
  return code ? "`" + out + "`" : out;
}

}  // namespace

// -------------------------------------------------------------------------------------------------
// Public interface

Config parse_config_text(const std::string& ini_text, const std::vector<std::string>& overrides,
                         const std::string& include_dir) {
  Settings settings;
  Reader(settings).read_text(ini_text, "", include_dir.empty() ? fs::path(".") : fs::path(include_dir));
  read_overrides(overrides, settings);
  return build(settings);
}

Config load_config(const std::string& ini_path, const std::vector<std::string>& overrides,
                   std::vector<std::string>* files) {
  Settings settings;
  if (!ini_path.empty()) Reader(settings, files).read_file(ini_path, ini_path);
  read_overrides(overrides, settings);
  return build(settings);
}

std::vector<std::pair<std::string, std::string>> config_values(const Config& config) {
  std::vector<std::pair<std::string, std::string>> v;
  for (const KeyDef& k : key_defs())
    if (k.written) v.emplace_back(k.name, k.get(config));
  return v;
}

std::string to_ini(const Config& config) {
  std::ostringstream os;
  os << "# shearcell configuration, fully resolved (every key; see docs/config.md)\n";
  std::string section;
  for (const auto& [name, value] : config_values(config)) {
    const auto dot = name.find('.');
    if (name.substr(0, dot) != section) {
      section = name.substr(0, dot);
      os << "\n[" << section << "]\n";
    }
    os << name.substr(dot + 1) << " = " << value << '\n';
  }
  return os.str();
}

const std::vector<KeyInfo>& config_keys() {
  static const std::vector<KeyInfo> keys = [] {
    const Config defaults;
    std::vector<KeyInfo> v;
    for (const KeyDef& k : key_defs()) v.push_back({k.name, k.unit, k.get(defaults), k.range, k.description});
    return v;
  }();
  return keys;
}

void print_keys(std::ostream& os) {
  const auto& keys = config_keys();
  std::size_t w_name = 3, w_unit = 4, w_default = 7, w_range = 5;
  for (const KeyInfo& k : keys) {
    w_name = std::max(w_name, k.name.size());
    w_unit = std::max(w_unit, k.unit.size());
    w_default = std::max(w_default, k.default_value.size());
    w_range = std::max(w_range, k.range.size());
  }
  const auto row = [&](std::string_view a, std::string_view b, std::string_view c, std::string_view d,
                       std::string_view e) {
    const auto pad = [&](std::string_view s, std::size_t w) {
      os << s << std::string(w - s.size() + 2, ' ');
    };
    pad(a, w_name);
    pad(b, w_unit);
    pad(c, w_default);
    pad(d, w_range);
    os << e << '\n';
  };
  row("key", "unit", "default", "range", "description");
  for (const KeyInfo& k : keys) row(k.name, k.unit, k.default_value, k.range, k.description);
}

void print_keys_markdown(std::ostream& os) {
  os << "| key | unit | default | range | description |\n|---|---|---|---|---|\n";
  for (const KeyInfo& k : config_keys())
    os << "| " << markdown_cell(k.name, true) << " | " << markdown_cell(k.unit, true) << " | "
       << markdown_cell(k.default_value, true) << " | " << markdown_cell(k.range, true) << " | "
       << markdown_cell(k.description, false) << " |\n";
}

}  // namespace shearcell
