// Profiles re-binned from snapshots against the online profiles of the same run: two independent
// code paths (engine/observers/run_observers.cpp and analysis/snapshot_profiles.cpp). Short
// simulations through the program with snapshot_dt = profile_dt, so both see the same sample
// instants; with the same bins and `--window` = profile_window every window, the steady profile
// and the transients agree to 1e-12. Other bin counts: volume fractions times bin volumes add up
// to the particles' volume, centre counts to N, and every twelfth of the run has a profile.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "checkpoints/h5.hpp"
#include "checkpoints/run_file.hpp"
#include "core/units.hpp"
#include "support/programs.hpp"
#include "support/shortest.hpp"

using namespace shearcell;
namespace fs = std::filesystem;

namespace {

constexpr double duration = 0.3, sample_dt = 0.01, window = 0.05;
const char* const fields[] = {"nu", "vtheta", "vtheta_scaled", "d", "count"};

const std::vector<double>& field(const ProfileBins& b, int f) {
  const std::vector<double>* v[] = {&b.nu, &b.vtheta, &b.vtheta_scaled, &b.d, &b.count};
  return *v[f];
}

// |a - b| <= 1e-12 max(1, |a|); an undefined snapshot value (NaN: no particle volume or no
// centre in the bin) corresponds to the observer's 0 there.
::testing::AssertionResult same(double online, double snap) {
  if (std::isnan(snap) && online == 0.0) return ::testing::AssertionSuccess();
  if (std::abs(online - snap) <= 1e-12 * std::max(1.0, std::abs(online))) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "online " << online << " vs snapshots " << snap << " (difference "
                                       << online - snap << ")";
}

class AnalysisProfiles : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("shearcell_analysis_profiles_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    std::ofstream(dir_ / "empty.ini").flush();
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  // The run file of simulation `name` (fixed, oscillating or stress bottom), simulated on first
  // use (each test may run in its own process).
  static std::string run_file(const std::string& name) {
    const fs::path file = dir_ / name / "run.h5";
    if (fs::exists(file)) return file.string();
    const std::string common = " --set run.duration=" + std::to_string(duration) +
                               " --set output.snapshot_dt=" + std::to_string(sample_dt) +
                               " --set output.profile_dt=" + std::to_string(sample_dt) +
                               " --set output.profile_window=" + std::to_string(window);
    std::string extra;
    if (name == "oscillating")
      extra = " --set bottom.mode=oscillating --set bottom.amplitude=1 --set bottom.angular_frequency=230";
    if (name == "stress") extra = " --set bottom.mode=stress";
    const auto r =
        shearcell::testing::run_command(shearcell::testing::shearcell_bin() + " run " + (dir_ / "empty.ini").string() +
                                        common + extra + " --out " + (dir_ / name).string());
    EXPECT_EQ(r.status, 0) << name << ": " << r.output;
    return file.string();
  }
  static std::string analyze(const std::string& args, const std::string& out) {
    const std::string path = (dir_ / out).string();
    const auto r = shearcell::testing::run_command(std::string(SHEARCELL_BIN_DIR) + "/shearcell-analyze " + args +
                                                   " --out " + path);
    EXPECT_EQ(r.status, 0) << args << "\n" << r.output;
    return path;
  }
  // Row i of a [rows, bins] dataset of a result file.
  static std::vector<double> row(const h5::File& f, const std::string& path, std::size_t i) {
    const h5::Dataset d = f.dataset(path);
    const std::vector<double> v = d.read<double>(i, i + 1);
    return v;
  }

  // Every window, the steady profile and the transients of `--source snapshots --window` equal
  // the online ones.
  static void compare_with_online(const std::string& name) {
    SCOPED_TRACE(name);
    const std::string run = run_file(name);
    const shearcell::Profiles online = RunFileReader(run).profiles();
    ASSERT_EQ(online.windows.size(), static_cast<std::size_t>(std::lround(duration / window)));
    const std::string snap =
        analyze("profiles " + run + " --source snapshots --window " + std::to_string(window) + " --ybins " +
                    std::to_string(online.y_edges.size() - 1) + " --rbins " + std::to_string(online.r_edges.size() - 1),
                name + "_snap.h5");
    const std::string on = analyze("profiles " + run + " --source online", name + "_online.h5");
    const h5::File fs = h5::File::open_read(snap), fo = h5::File::open_read(on);

    // The bins.
    const std::vector<double> ye = fs.dataset("profiles/y_edges").read<double>(),
                              re = fs.dataset("profiles/r_edges").read<double>();
    ASSERT_EQ(ye.size(), online.y_edges.size());
    ASSERT_EQ(re.size(), online.r_edges.size());
    for (std::size_t i = 0; i < ye.size(); ++i) EXPECT_NEAR(ye[i], online.y_edges[i], 1e-12) << i;
    for (std::size_t i = 0; i < re.size(); ++i) EXPECT_NEAR(re[i], online.r_edges[i], 1e-12) << i;

    // Window by window.
    const std::vector<double> tf = fs.dataset("profiles/windows/t_from").read<double>();
    const std::vector<double> tt = fs.dataset("profiles/windows/t_to").read<double>();
    const std::vector<std::int64_t> ns = fs.dataset("profiles/windows/n_samples").read<std::int64_t>();
    ASSERT_EQ(tf.size(), online.windows.size());
    std::size_t checked = 0;
    for (std::size_t w = 0; w < online.windows.size(); ++w) {
      const ProfileWindow& o = online.windows[w];
      EXPECT_NEAR(tf[w], o.t_from, 1e-12) << w;
      EXPECT_NEAR(tt[w], o.t_to, 1e-12) << w;
      EXPECT_EQ(ns[w], o.n_samples) << w;
      for (int f = 0; f < 5; ++f)
        for (const bool y : {true, false}) {
          const std::vector<double> s = row(fs, std::string("profiles/windows/") + (y ? "y_" : "r_") + fields[f], w);
          const std::vector<double>& ov = field(y ? o.y : o.r, f);
          ASSERT_EQ(s.size(), ov.size());
          for (std::size_t b = 0; b < s.size(); ++b) {
            EXPECT_TRUE(same(ov[b], s[b])) << "window " << w << " " << (y ? "y_" : "r_") << fields[f] << " bin " << b;
            ++checked;
          }
        }
    }
    EXPECT_EQ(checked, online.windows.size() * 5 * (ye.size() - 1 + re.size() - 1));

    // The averages built from the windows: steady and the twelve transients.
    EXPECT_EQ(fs.group("profiles/steady").attr_int64("n_samples"), fo.group("profiles/steady").attr_int64("n_samples"));
    EXPECT_GT(fs.group("profiles/steady").attr_int64("n_samples"), 0);
    for (const char* group : {"steady", "transient"})
      for (int f = 0; f < 5; ++f)
        for (const char* family : {"y_", "r_"}) {
          const std::string path = std::string("profiles/") + group + "/" + family + fields[f];
          const std::vector<double> s = fs.dataset(path).read<double>(), o = fo.dataset(path).read<double>();
          ASSERT_EQ(s.size(), o.size()) << path;
          for (std::size_t b = 0; b < s.size(); ++b) {
            if (std::isnan(o[b])) {
              EXPECT_TRUE(std::isnan(s[b])) << path << " " << b;  // a twelfth without a window
              continue;
            }
            EXPECT_TRUE(same(o[b], s[b])) << path << " " << b;
          }
        }
  }

  static inline fs::path dir_;
};

}  // namespace

TEST_F(AnalysisProfiles, RebinnedSnapshotsEqualTheOnlineProfilesFixedBottom) { compare_with_online("fixed"); }
TEST_F(AnalysisProfiles, RebinnedSnapshotsEqualTheOnlineProfilesOscillatingBottom) {
  compare_with_online("oscillating");
}
TEST_F(AnalysisProfiles, RebinnedSnapshotsEqualTheOnlineProfilesStressControlledBottom) {
  compare_with_online("stress");
}

TEST_F(AnalysisProfiles, OtherBinCountsConserveTheParticleVolumeAndCoverEveryTwelfth) {
  const std::string run = run_file("fixed");
  const RunFileReader reader(run);
  const std::vector<double> d = reader.snapshot_diameters();
  const std::vector<double> times = reader.snapshot_times();
  // the initial state at t = 0 and one snapshot every sample_dt
  ASSERT_EQ(times.size(), static_cast<std::size_t>(std::lround(duration / sample_dt)) + 1);
  double volume = 0.0, dsum = 0.0;
  for (double di : d) {
    volume += units::sphere_volume(di);
    dsum += di;
  }
  const RunHeader& h = reader.header();
  const double base = units::pi * (h.r_outer * h.r_outer - h.r_inner * h.r_inner);
  for (const auto& [ny, nr] : {std::pair{7, 3}, std::pair{1, 1}, std::pair{23, 9}}) {
    SCOPED_TRACE("ybins " + std::to_string(ny) + ", rbins " + std::to_string(nr));
    const std::string out = analyze(
        "profiles " + run + " --source snapshots --ybins " + std::to_string(ny) + " --rbins " + std::to_string(nr),
        "bins_" + std::to_string(ny) + "_" + std::to_string(nr) + ".h5");
    const h5::File f = h5::File::open_read(out);
    const std::vector<double> ye = f.dataset("profiles/y_edges").read<double>(),
                              re = f.dataset("profiles/r_edges").read<double>();
    ASSERT_EQ(ye.size(), static_cast<std::size_t>(ny + 1));
    ASSERT_EQ(re.size(), static_cast<std::size_t>(nr + 1));
    EXPECT_EQ(ye.front(), 0.0);
    EXPECT_EQ(ye.back(), h.y_top);
    EXPECT_EQ(re.front(), h.r_inner);
    EXPECT_EQ(re.back(), h.r_outer);
    // Sum over the bins of nu V_bin, sum of counts, sum of count x d, for one profile.
    const auto check = [&](const std::string& group, std::size_t i, std::int64_t samples) {
      SCOPED_TRACE(group + " " + std::to_string(i));
      ASSERT_GT(samples, 0);
      for (const bool y : {true, false}) {
        const std::string p = "profiles/" + group + "/" + (y ? "y_" : "r_");
        // steady: 1-D [bins]; transient: [12, bins].
        const auto get = [&](const std::string& name) {
          return group == "steady" ? f.dataset(p + name).read<double>() : row(f, p + name, i);
        };
        const std::vector<double> nu = get("nu"), cnt = get("count"), dm = get("d");
        ASSERT_EQ(nu.size(), static_cast<std::size_t>(y ? ny : nr));
        double v = 0.0, n = 0.0, ds = 0.0;
        for (std::size_t b = 0; b < nu.size(); ++b) {
          const double bin =
              y ? base * (ye[b + 1] - ye[b]) : units::pi * (re[b + 1] * re[b + 1] - re[b] * re[b]) * h.y_top;
          v += nu[b] * bin;
          n += cnt[b];
          if (cnt[b] > 0.0) ds += cnt[b] * dm[b];
        }
        EXPECT_NEAR(v, volume, 1e-12 * volume) << (y ? "y" : "r");
        EXPECT_NEAR(n, static_cast<double>(d.size()), 1e-12 * static_cast<double>(d.size())) << (y ? "y" : "r");
        EXPECT_NEAR(ds, dsum, 1e-12 * dsum) << (y ? "y" : "r");
      }
    };
    // The steady profile: the snapshots in the last quarter [0.225, 0.3) s: 0.23 ... 0.29.
    const h5::Group steady = f.group("profiles/steady");
    EXPECT_EQ(steady.attr_int64("n_samples"), 7);
    check("steady", 0, steady.attr_int64("n_samples"));
    // Twelve transients, one per twelfth of the run, each holding its snapshots.
    const std::vector<double> tf = f.dataset("profiles/transient/t_from").read<double>();
    const std::vector<double> tt = f.dataset("profiles/transient/t_to").read<double>();
    const std::vector<std::int64_t> ns = f.dataset("profiles/transient/n_samples").read<std::int64_t>();
    ASSERT_EQ(ns.size(), 12u);
    EXPECT_EQ(f.dataset("profiles/transient/y_nu").rows(), 12u);
    EXPECT_EQ(f.dataset("profiles/transient/y_nu").row_size(), static_cast<std::size_t>(ny));
    EXPECT_EQ(f.dataset("profiles/transient/r_nu").row_size(), static_cast<std::size_t>(nr));
    std::int64_t total = 0;
    for (std::size_t k = 0; k < 12; ++k) {
      const double a = duration * k / 12.0, b = duration * (k + 1) / 12.0;
      EXPECT_GE(tf[k], a - 1e-9) << k;
      EXPECT_LT(tt[k], b + 1e-9) << k;
      total += ns[k];
      check("transient", k, ns[k]);
    }
    EXPECT_EQ(total, static_cast<std::int64_t>(times.size()));
  }
}

// A mean over nothing is undefined, NaN in the result, never the run file's 0: over an
// oscillating bottom (amplitude 1 <d>) the lowest of 20 y bins is without a centre or without
// particle volume in some windows. In every window, the steady profile and each transient, of the
// online profiles and the re-binned ones: d is NaN exactly where count is not > 0, and where it is
// defined it lies within the particles' diameters (a zero averaged in as a value would pull it
// below); v_theta and v_theta/(Omega_top rho) are NaN exactly where nu is not > 0.
TEST_F(AnalysisProfiles, AMeanOverNothingIsNaNNotZero) {
  const std::string run = run_file("oscillating");
  const std::vector<double> diam = RunFileReader(run).snapshot_diameters();
  ASSERT_FALSE(diam.empty());
  const auto [d_min, d_max] = std::minmax_element(diam.begin(), diam.end());
  const std::string online = analyze("profiles " + run + " --source online", "nothing_online.h5");
  const std::string snap = analyze("profiles " + run + " --source snapshots --ybins 20 --window " + std::to_string(window),
                                   "nothing_snap.h5");
  int without_centre = 0, without_volume = 0, defined = 0;
  for (const std::string& out : {online, snap}) {
    SCOPED_TRACE(out);
    const h5::File f = h5::File::open_read(out);
    std::vector<std::string> groups = {"steady", "transient"};
    if (out == snap) groups.push_back("windows");
    for (const std::string& group : groups)
      for (const char* family : {"y_", "r_"}) {
        const std::string p = "profiles/" + group + "/" + family;
        const auto get = [&](const char* name) { return f.dataset(p + name).read<double>(); };
        const std::vector<double> d = get("d"), count = get("count"), nu = get("nu"), vt = get("vtheta"),
                                  vs = get("vtheta_scaled");
        ASSERT_EQ(d.size(), count.size()) << p;
        ASSERT_EQ(vt.size(), nu.size()) << p;
        for (std::size_t i = 0; i < d.size(); ++i) {
          EXPECT_EQ(std::isnan(d[i]), !(count[i] > 0.0)) << p << "d [" << i << "] = " << d[i] << ", count " << count[i];
          if (std::isfinite(d[i])) {
            EXPECT_GE(d[i], *d_min * (1 - 1e-12)) << p << "d [" << i << "]";
            EXPECT_LE(d[i], *d_max * (1 + 1e-12)) << p << "d [" << i << "]";
            ++defined;
          }
          EXPECT_EQ(std::isnan(vt[i]), !(nu[i] > 0.0)) << p << "vtheta [" << i << "] = " << vt[i] << ", nu " << nu[i];
          EXPECT_EQ(std::isnan(vs[i]), !(nu[i] > 0.0)) << p << "vtheta_scaled [" << i << "] = " << vs[i];
          if (group == "windows" && count[i] == 0.0) ++without_centre;
          if (group == "windows" && nu[i] == 0.0) ++without_volume;
        }
      }
  }
  EXPECT_GT(without_centre, 0) << "no window had a bin without a centre: the check saw none";
  EXPECT_GT(defined, 0);
  std::cout << "windows' bins without a centre: " << without_centre << ", without particle volume: " << without_volume
            << "\n";
}

// The joint (y bin, shell) velocity profiles: their weights summed over the shells are the y bins'
// solid volume and summed over the y bins the shells' (so every sphere is split by its slab and
// shell shares), and averaged with those weights they give the y and the radial profiles.
TEST_F(AnalysisProfiles, JointProfilesAverageToTheYAndRadialProfiles) {
  const std::string run = run_file("fixed");
  const RunHeader h = RunFileReader(run).header();
  const double base = units::pi * (h.r_outer * h.r_outer - h.r_inner * h.r_inner);
  const std::size_t ny = 10, nr = 5;
  const std::string out = analyze("profiles " + run + " --source snapshots --ybins 10 --rbins 5", "joint.h5");
  const h5::File f = h5::File::open_read(out);
  const auto get = [&](const std::string& name) { return f.dataset("profiles/steady/" + name).read<double>(); };
  const std::vector<double> w = get("yr_weight"), vt = get("yr_vtheta"), vs = get("yr_vtheta_scaled"), n = get("yr_count");
  const std::vector<double> ye = f.dataset("profiles/y_edges").read<double>(), re = f.dataset("profiles/r_edges").read<double>();
  ASSERT_EQ(w.size(), ny * nr);
  double count = 0.0;
  for (double c : n) count += c;
  EXPECT_NEAR(count, 2000.0, 1e-9) << "every centre in one joint bin";
  for (const bool along_y : {true, false}) {
    SCOPED_TRACE(along_y ? "summed over the shells" : "summed over the y bins");
    const std::string p = along_y ? "y_" : "r_";
    const std::vector<double> nu = get(p + "nu"), v1 = get(p + "vtheta"), s1 = get(p + "vtheta_scaled");
    for (std::size_t a = 0; a < (along_y ? ny : nr); ++a) {
      double ws = 0.0, wv = 0.0, wsc = 0.0;
      for (std::size_t b = 0; b < (along_y ? nr : ny); ++b) {
        const std::size_t j = along_y ? a * nr + b : b * nr + a;
        if (!(w[j] > 0.0)) continue;
        ws += w[j];
        wv += w[j] * vt[j];
        wsc += w[j] * vs[j];
      }
      const double bin = along_y ? base * (ye[a + 1] - ye[a]) : units::pi * (re[a + 1] * re[a + 1] - re[a] * re[a]) * h.y_top;
      EXPECT_NEAR(ws, nu[a] * bin, 1e-11 * bin) << a;
      EXPECT_NEAR(wv / ws, v1[a], 1e-11 * (1.0 + std::abs(v1[a]))) << a;
      EXPECT_NEAR(wsc / ws, s1[a], 1e-11 * (1.0 + std::abs(s1[a]))) << a;
    }
  }
}

// The numbers of the JSON array `key` in a summary object, or in its "steady" object (null as NaN).
std::vector<double> json_array(const std::string& json, const std::string& key) {
  const auto j = nlohmann::json::parse(json);
  const auto& a = j.contains(key) ? j[key] : j["steady"][key];
  std::vector<double> v;
  for (const auto& x : a) v.push_back(x.is_null() ? std::nan("") : x.get<double>());
  return v;
}

// docs/analysis.md, "profiles RUN": the profiles' summary gives the bins: their edges and the steady
// profile bin by bin, the numbers of the result file.
TEST_F(AnalysisProfiles, TheSummaryGivesTheBins) {
  const std::string run = run_file("fixed"), out = (dir_ / "summary.h5").string();
  const auto r = shearcell::testing::run_command(std::string(SHEARCELL_BIN_DIR) + "/shearcell-analyze profiles " + run +
                                                 " --source snapshots --summary json --out " + out);
  ASSERT_EQ(r.status, 0) << r.output;
  const h5::File f = h5::File::open_read(out);
  for (const std::string name : {"y_edges", "r_edges"})
    EXPECT_EQ(json_array(r.output, name), f.dataset("profiles/" + name).read<double>()) << name;
  for (const std::string name : {"y_nu", "y_vtheta_scaled", "y_count", "r_nu", "r_vtheta", "r_d"}) {
    const std::vector<double> a = json_array(r.output, name), b = f.dataset("profiles/steady/" + name).read<double>();
    ASSERT_EQ(a.size(), b.size()) << name;
    for (std::size_t i = 0; i < a.size(); ++i)  // the same bits (or both undefined: NaN, null in JSON)
      EXPECT_TRUE(std::isnan(b[i]) ? std::isnan(a[i]) : shearcell::testing::same_bits(a[i], b[i]))
          << name << " " << i << ": " << a[i] << " " << b[i];
  }
}

TEST_F(AnalysisProfiles, WindowOptionErrors) {
  const std::string run = run_file("fixed");
  const std::string a = std::string(SHEARCELL_BIN_DIR) + "/shearcell-analyze profiles " + run;
  for (const std::string& args :
       {std::string(" --source online --window 0.05"), std::string(" --source snapshots --window 0"),
        std::string(" --source snapshots --window -1"), std::string(" --source snapshots --window 1")}) {
    const auto r = shearcell::testing::run_command(a + args + " --summary json");
    EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << args << "\n" << r.output;
  }
}
