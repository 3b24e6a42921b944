// Issue 26, "every number written is finite and checked": inputs whose derived quantities overflow
// or make the scene impossible are refused before the packing (exit 2, one line naming the key,
// its value and the derived value); a collision or prediction that is not finite stops the run
// (exit 3, SimulationError) before anything of it is booked or logged; and a fast subset of
// scripts/bad-input-sweep.py, which runs every key's extremes.
#include <gtest/gtest.h>

#include <hdf5.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "checkpoints/checkpoint_file.hpp"
#include "engine/app/state_io.hpp"
#include "core/error.hpp"
#include "core/numerical_range.hpp"
#include "physics/root_finder.hpp"
#include "engine/init/initial_state.hpp"
#include "engine/scene/config.hpp"
#include "engine/scene/scene.hpp"
#include "engine/simulation/simulation.hpp"
#include "tests/support/error_of.hpp"
#include "tests/support/programs.hpp"

namespace fs = std::filesystem;

namespace shearcell {
namespace {

using testing::run_command;
using testing::shearcell_bin;

fs::path scratch(const std::string& name) { return testing::scratch_path("derived_limits", name); }

struct Timed {
  testing::CommandResult result;
  double seconds = 0.0;
};

// `shearcell run` of the default configuration with overrides; a `timeout` stops an old binary
// that would run for minutes, so that the test fails in seconds instead.
Timed run_with(const std::string& name, const std::string& sets, const std::string& prefix = "") {
  const fs::path out = scratch(name);
  const auto start = std::chrono::steady_clock::now();
  Timed t;
  t.result = run_command(prefix + "SHEARCELL_NO_FSYNC=1 timeout 60 " + shearcell_bin() + " run '' " + sets +
                         " --set run.checkpoint_wall=0 --out " + out.string());
  t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return t;
}

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

void expect_refused(const Timed& t, const std::vector<std::string>& fragments, double max_seconds = 10.0) {
  EXPECT_EQ(t.result.status, 2) << t.result.output;
  EXPECT_EQ(lines(t.result.output), 1) << t.result.output;
  EXPECT_LT(t.seconds, max_seconds) << t.result.output;
  for (const std::string& f : fragments) EXPECT_NE(t.result.output.find(f), std::string::npos) << t.result.output;
}

using shearcell::testing::error_of;

// The non-finite values in every float dataset of an HDF5 file.
std::vector<std::string> non_finite_datasets(const fs::path& file) {
  struct Visit {
    hid_t file;
    std::vector<std::string> bad;
  } visit{H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), {}};
  EXPECT_GE(visit.file, 0) << file;
  H5Ovisit(
      visit.file, H5_INDEX_NAME, H5_ITER_NATIVE,
      [](hid_t obj, const char* name, const H5O_info_t* info, void* data) -> herr_t {
        auto& v = *static_cast<Visit*>(data);
        if (info->type != H5O_TYPE_DATASET) return 0;
        const hid_t ds = H5Dopen2(obj, name, H5P_DEFAULT);
        const hid_t type = H5Dget_type(ds);
        if (H5Tget_class(type) == H5T_FLOAT) {
          const hid_t space = H5Dget_space(ds);
          const hssize_t n = H5Sget_simple_extent_npoints(space);
          std::vector<double> x(static_cast<std::size_t>(n));
          if (n > 0) H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, x.data());
          for (double value : x)
            if (!std::isfinite(value)) {
              v.bad.push_back(name);
              break;
            }
          H5Sclose(space);
        }
        H5Tclose(type);
        H5Dclose(ds);
        return 0;
      },
      &visit);
  H5Fclose(visit.file);
  return visit.bad;
}

// ---------------------------------------------------------------------------------------------
// Refused before the packing

// top.omega = 1e308 (inside its range) ran to exit 0 with NaN impulses in /log/walls and NaN
// velocities in the checkpoint; with glued particles it ended in "internal error: earliest_root:
// fsecond_bound = inf" (exit 1).
TEST(DerivedLimits, ATopWallSpeedBeyondTheDoublesIsRefused) {
  for (const std::string glued : {"0", "100"}) {
    SCOPED_TRACE("top.glued = " + glued);
    const Timed t = run_with("omega-" + glued, "--set top.omega=1e308 --set top.glued=" + glued);
    expect_refused(t, {"top.omega = 1e308", "top-wall speed |Omega| R_o = 1.2e+309 <d>/s", "1e100"});
    EXPECT_FALSE(fs::exists(scratch("omega-" + glued) / "run.h5"));
  }
  // Each surface speed and the thermal speed, named by its key.
  EXPECT_NE(error_of<InputError>([] { parse_config_text("", {"bottom.omega=-1e100"}); })
                .find("bottom.omega = -1e100: gives a bottom-wall speed |Omega| R_o = 1.2e+101"),
            std::string::npos);
  EXPECT_NE(error_of<InputError>([] {
              parse_config_text("", {"bottom.mode=oscillating", "bottom.amplitude=1e99", "run.duration=1e-120"});
            }).find("bottom.amplitude = 1e99: gives an oscillating-bottom speed A omega = 2.3e+101"),
            std::string::npos);
  EXPECT_NE(error_of<InputError>([] { parse_config_text("", {"particles.temperature=1e308"}); })
                .find("particles.temperature = 1e308: gives an initial thermal speed sqrt(3 T) = 1.73e+154"),
            std::string::npos);
  EXPECT_NE(error_of<InputError>([] { parse_config_text("", {"bottom.mode=stress", "bottom.vmax=1e200"}); })
                .find("bottom.vmax = 1e200: gives a stress-wall speed = 1e+200"),
            std::string::npos);
  // An acceleration the root searches cannot bound: A omega^2 with a tiny amplitude.
  EXPECT_NE(error_of<InputError>([] {
              parse_config_text("", {"bottom.mode=oscillating", "bottom.amplitude=1e-300", "bottom.angular_frequency=1e260",
                                     "output.series_dt=0.1", "output.profile_dt=0.1"});
            }).find("acceleration of 1e+220"),
            std::string::npos);
}

// run.start_time = 1e12 was accepted; the final state had pair overlaps of ~1e-3 <d>. Contacts are
// placed to ulp(t) V (docs/reliability.md, "Numerical range"): at V = 120 <d>/s the 1e-9 <d> invariant holds for
// t < 2^16 s.
TEST(DerivedLimits, ARunEndingBeyondThePrecisionLimitIsRefused) {
  expect_refused(run_with("t0", "--set run.start_time=1e12"),
                 {"run.start_time = 1e12", "ulp(t) = 0.000122 s", "V = 120 <d>/s", "0.0146 <d>", "65536 s (2^16)"});
  EXPECT_EQ(numerical_range::precise_until(120.0), 65536.0);
  EXPECT_EQ(numerical_range::precise_until(0.0), std::numeric_limits<double>::infinity());
  const Config typical = parse_config_text("", {});
  EXPECT_EQ(typical.fastest_speed(), 120.0);  // |Omega_top| R_o = 10 x 12 <d>/s
  EXPECT_EQ(typical.latest_time(), 65536.0);
  EXPECT_NO_THROW(parse_config_text("", {"run.start_time=65535", "run.duration=0.5"}));
  EXPECT_NE(error_of<InputError>([] { parse_config_text("", {"run.start_time=65535", "run.duration=1"}); })
                .find("run.start_time = 65535: the run ends at t = 6.55e+04 s"),
            std::string::npos);
  // Twice the speed, half the time; the speed's key is named when only it was given.
  EXPECT_EQ(parse_config_text("", {"top.omega=20"}).latest_time(), 32768.0);
  EXPECT_NE(error_of<InputError>([] { parse_config_text("", {"top.omega=1e10"}); })
                .find("top.omega = 1e10: gives a top-wall speed |Omega| R_o = 1.2e+11 <d>/s, at which the run's end"),
            std::string::npos);
  // Nothing moves: no limit from the speeds.
  const Config still = parse_config_text("", {"top.omega=0", "particles.temperature=0"});
  EXPECT_EQ(still.fastest_speed(), 0.0);
  EXPECT_EQ(still.latest_time(), std::ldexp(still.output.series_dt, 52));
}

// particles.n = 10^8 ended after 48 s at 4.7 GB in "internal error: std::bad_alloc". Under an
// address-space limit of 16 GiB (any machine) the memory estimate refuses it at once; 2^31 - 1
// particles exceed any machine's memory.
TEST(DerivedLimits, AParticleCountBeyondTheMachinesMemoryIsRefusedAtOnce) {
  expect_refused(run_with("n1e8", "--set particles.n=100000000", "ulimit -v 16777216; "),
                 {"particles.n = 100000000: a run of this size needs about", "GiB", "400 B",
                  "address-space limit (ulimit -v) 16 GiB", "MemTotal"});
  expect_refused(run_with("nmax", "--set particles.n=2147483647"), {"particles.n = 2147483647", "MemTotal"});
  // A grid too large for memory, from a length.
  expect_refused(run_with("height", "--set cell.height=1e9 --set particles.n=100"),
                 {"cell.height = 1000000000: a run of this size needs about", "5.16e+11 grid cells at 40 B"});
}

// cell.nu = 0.70 and 0.73 were refused as infeasible only after 3.5 minutes of silent relaxation.
TEST(DerivedLimits, PackingsDenserThanThePackerReachesAreRefusedInSeconds) {
  for (const std::string nu : {"0.70", "0.73"}) {
    SCOPED_TRACE("cell.nu = " + nu);
    expect_refused(run_with("nu-" + nu, "--set cell.nu=" + nu),
                   {"cell.nu = " + nu.substr(0, nu.size() - (nu.back() == '0' ? 1 : 0)), "infeasible packing",
                    "the packing reaches in this Couette cell"});
  }
  expect_refused(run_with("nu-periodic", "--set cell.geometry=periodic --set cell.nu=0.70"),
                 {"cell.nu = 0.7", "infeasible packing", "the packing reaches in a periodic box"});
  // The limits themselves (measured: docs/config.md, Dense packings), just below them packed.
  const Config c = parse_config_text("", {"cell.nu=0.6"});
  Rng rng(c.run.seed);
  const std::vector<double> d = draw_diameters(c, rng);
  const Scene s = make_scene(c, d);
  EXPECT_NE(error_of<InputError>([&] { check_packing_reach(s, solid_volume(d), volume_source(c)); })
                .find("cell.nu = 0.6: infeasible packing: the free particles would fill a volume fraction of 0.6"),
            std::string::npos);
  EXPECT_NO_THROW(check_packing_reach(s, 0.999 * packing_reach(s, s.height) * s.packing_volume(), volume_source(c)));
  // The reach: 0.64 in the periodic box, less by the walls in the Couette cell (the default cell
  // at 0.575: S/V = 2/4 + 2/7.32 <d>^-1; a cell four times as high at 0.592).
  EXPECT_NEAR(packing_reach(s, 1057.7 / (0.575 * s.annulus_area())), 0.575, 0.001);
  EXPECT_NEAR(packing_reach(s, 29.02), 0.592, 0.001);
  EXPECT_EQ(packing_reach(s, 0.5), packing_reach(s, 1.0));  // beyond the measured walls: not lower
}

// Below the reach a packing near it can take minutes: the first relaxation says so on stderr after
// 2 s and every 5 s (the test hook makes it say so at once).
TEST(DerivedLimits, ALongPackingPrintsProgress) {
  const Timed t = run_with("progress", "--set cell.nu=0.5 --set run.duration=1e-6", "SHEARCELL_TEST_PROGRESS_AFTER_S=0 ");
  EXPECT_EQ(t.result.status, 0) << t.result.output;
  EXPECT_NE(t.result.output.find("shearcell: packing 2000 particles at a volume fraction of 0.5: relaxation step 0 of "
                                 "at most 200000, largest overlap "),
            std::string::npos)
      << t.result.output;
}

// bottom.amplitude = 30 in a cell whose height from cell.nu is 10.5 ran 100 s of CPU before
// "inelastic collapse".
TEST(DerivedLimits, AnAmplitudeThatDoesNotFitTheDerivedHeightIsRefused) {
  expect_refused(run_with("a30", "--set bottom.mode=oscillating --set bottom.amplitude=30"),
                 {"bottom.amplitude = 30", "H - A = -19.5 <d>", "H = 10.5 <d> (from cell.nu = 0.4)", "no room"});
  // At its highest the wall may squeeze the particles only up to what the packing reaches.
  const auto scene_of = [](double amplitude) {
    const Config c = parse_config_text("", {"bottom.mode=oscillating", "bottom.amplitude=" + std::to_string(amplitude)});
    Rng rng(c.run.seed);
    const std::vector<double> d = draw_diameters(c, rng);
    return std::make_pair(c, d);
  };
  {
    const auto [c, d] = scene_of(4.0);  // (H - A) = 6.5: 0.645 of it
    EXPECT_NE(error_of<InputError>([&] {
                check_packing_reach(make_scene(c, d), solid_volume(d), volume_source(c));
              }).find("a volume fraction of 0.645"),
              std::string::npos);
  }
  {
    const auto [c, d] = scene_of(2.0);  // 0.49
    EXPECT_NO_THROW(check_packing_reach(make_scene(c, d), solid_volume(d), volume_source(c)));
  }
  // A height from cell.nu that holds no particle.
  const std::string flat = error_of<InputError>([] { Simulation sim(parse_config_text("", {"cell.r_outer=300"})); });
  EXPECT_NE(flat.find("cell.nu = 0.4: gives a cell height H = V_free / (nu pi (R_o^2 - R_i^2)) = 0.00"),
            std::string::npos)
      << flat;
  EXPECT_NE(flat.find("must be > particles.d_max = 1.1 <d>"), std::string::npos) << flat;
  // Coordinates where positions no longer resolve 1e-9 <d> (a long periodic box of large spheres).
  const std::string far = error_of<InputError>([] {
    Simulation sim(parse_config_text("", {"cell.geometry=periodic", "cell.box=9e6,4e5,4e5", "particles.n=1",
                                          "particles.d_min=1e5", "particles.d_max=1e5", "cell.r_inner=1",
                                          "cell.r_outer=3e5"}));
  });
  EXPECT_NE(far.find("cell.box = 9000000,400000,400000: gives a periodic box side of 9e+06 <d>, where positions "
                     "resolve only to ulp(x) = 1.86e-09 <d>"),
            std::string::npos)
      << far;
}

// ---------------------------------------------------------------------------------------------
// Stopped while running

// A small run's state with particle 7 changed (`edit` on the checkpoint's arrays): what a state from
// another run or a checkpoint with a valid checksum can hold (finite and positive, so the loader
// takes it), though no configuration makes it.
struct EditedState {
  Config config;
  EngineState state;
  fs::path run;  // a run directory whose newest checkpoint holds the state
};

template <class Edit>
EditedState edited_state(const std::string& name, Edit&& edit) {
  const fs::path dir = scratch(name);
  const auto r = run_command("SHEARCELL_NO_FSYNC=1 " + shearcell_bin() + " run '' --set particles.n=300 " +
                             "--set cell.r_inner=3 --set cell.r_outer=7 --set run.duration=0.01 --out " + dir.string());
  EXPECT_EQ(r.status, 0) << r.output;
  fs::path newest;
  for (const auto& e : fs::directory_iterator(dir / "checkpoints"))
    if (e.path().extension() == ".h5" && e.path() > newest) newest = e.path();
  CheckpointData data = read_checkpoint_file(newest);
  edit(data);
  write_checkpoint_file(newest, data);  // a valid checksum over the edited state
  EditedState out;
  out.config = parse_config_text(data.config, {});
  out.run = dir;
  out.state = load_engine_state(data);
  return out;
}

// A collision whose outcome is not finite stops the run before the collision is booked, logged or
// predicted from, naming the particle, the event, the time and the likely cause. Here particle 7
// is a sphere of radius 5e-321 <d>: its spin jumps by ~1/radius, to inf, and its energy with it.
// (Before, the run went on with NaN energies in its totals and series.)
TEST(DerivedLimits, ANonFiniteCollisionOutcomeStopsTheRunNamingTheParticle) {
  EditedState f = edited_state("collision", [](CheckpointData& d) { d.f64.at("particles.radius")[7] = 5e-321; });
  Simulation sim(f.config, f.state);
  const std::string m = error_of<SimulationError>([&] { sim.run_until(f.config.run.start_time + 1.0); });
  EXPECT_NE(m.find("non-finite outcome of a collision of particle "), std::string::npos) << m;
  for (const char* part : {"particle 7 velocity (", "(event ", " collision): ", "impulse (",
                           "likely cause: particle 7's radius, 4.9", "is below the contact resolution"})
    EXPECT_NE(m.find(part), std::string::npos) << m;
  const Totals& t = sim.totals();
  for (double x : t.work) EXPECT_TRUE(std::isfinite(x));
  for (double x : t.dissipated_wall) EXPECT_TRUE(std::isfinite(x));
  EXPECT_TRUE(std::isfinite(t.dissipated_pp));
  EXPECT_TRUE(std::isfinite(t.work_glued));

  // Through the program (resuming the run from that checkpoint): exit 3, one line, and nothing
  // non-finite written.
  const auto r = run_command("SHEARCELL_NO_FSYNC=1 " + shearcell_bin() + " resume " + f.run.string() + " --until 2");
  EXPECT_EQ(r.status, 3) << r.output;
  EXPECT_EQ(lines(r.output), 1) << r.output;
  EXPECT_NE(r.output.find("shearcell: simulation stopped: non-finite outcome of a collision of particle "),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("particle 7's radius"), std::string::npos) << r.output;
  EXPECT_EQ(non_finite_datasets(f.run / "run.h5"), std::vector<std::string>{});
  for (const auto& e : fs::directory_iterator(f.run / "checkpoints"))
    EXPECT_EQ(non_finite_datasets(e.path()), std::vector<std::string>{}) << e.path();
}

// A state from elsewhere (init.from, a resumed checkpoint) under an oscillating bottom that leaves it
// no room at its highest is refused alike.
TEST(DerivedLimits, AStateUnderAnAmplitudeThatDoesNotFitIsRefused) {
  EditedState f = edited_state("room", [](CheckpointData&) {});
  Config c = f.config;
  c.bottom.mode = BottomMode::oscillating;
  c.bottom.amplitude = 30.0;
  EXPECT_NE(error_of<InputError>([&] { Simulation sim(c, f.state); }).find("bottom.amplitude = 30: at its highest"),
            std::string::npos);
}

// A state moving faster than the engine's arithmetic holds: at 1e300 <d>/s every contact time of
// the particle was NaN (the quadratics overflow), so it got no event at all and its infinite
// energy went into the series and checkpoints. Refused when the engine is built.
TEST(DerivedLimits, AStateFasterThanTheDoublesHoldIsRefused) {
  EditedState f = edited_state("fast", [](CheckpointData& d) {
    d.f64.at("particles.v")[3 * 7] = 1e300;
    d.f64.at("particles.v")[3 * 7 + 2] = 1e300;
  });
  const std::string m = error_of<StateError>([&] { Simulation sim(f.config, f.state); });
  EXPECT_NE(m.find("state: particle 7 moves at 1.41e+300 <d>/s"), std::string::npos) << m;
  // Resumed, the program names the checkpoint it read the state from (exit status 4, one line).
  const auto r = run_command("SHEARCELL_NO_FSYNC=1 " + shearcell_bin() + " resume " + f.run.string() + " --until 2");
  EXPECT_EQ(r.status, 4) << r.output;
  EXPECT_EQ(lines(r.output), 1) << r.output;
  EXPECT_NE(r.output.find("checkpoints/ckpt-"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(": state: particle 7 moves at 1.41e+300 <d>/s"), std::string::npos) << r.output;
}

// A root search that meets a bound beyond the doubles (omega^2 R_g of a top wall at 1e308 rad/s) was
// std::invalid_argument, reported as an internal error (exit 1); it is a SimulationError now.
TEST(DerivedLimits, ARootSearchOnNonFiniteBoundsIsASimulationError) {
  const auto f = [](double t) { return GapSample{1.0 - t, -1.0}; };
  const std::string m = error_of<SimulationError>([&] { earliest_root(f, 0.0, 1.0, 1.0, INFINITY, 1e-12); });
  EXPECT_NE(m.find("fsecond_bound = inf is not finite"), std::string::npos) << m;
  EXPECT_THROW(earliest_root(f, 0.0, NAN, 1.0, 0.0, 1e-12), RootSearchError);
}

// ---------------------------------------------------------------------------------------------
// The sweep's representative subset (the whole sweep: scripts/bad-input-sweep.py, by hand)

TEST(DerivedLimits, BadInputSweepSubsetHasNoInternalErrorCrashOrNonFiniteOutput) {
  const std::string keys =
      "top.omega,bottom.omega,particles.temperature,bottom.amplitude,bottom.angular_frequency,bottom.vmax,"
      "run.start_time,run.duration,cell.r_outer,cell.height,particles.n,particles.d_min,bottom.phase";
  const auto r = run_command("/usr/bin/python3 " + testing::source_dir() + "/scripts/bad-input-sweep.py --quick --cap 4 "
                             "--bin " + shearcell_bin() + " --keys " + keys);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("failures: 0"), std::string::npos) << r.output;
  std::cout << r.output;
}

}  // namespace
}  // namespace shearcell
