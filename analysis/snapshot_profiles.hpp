#pragma once
// Profiles (docs/analysis.md): velocity, volume fraction and mean diameter per y bin and radial shell,
// for the steady window [t_from, t_to) and transiently for every twelfth of the run.
//  * online: the run's /profiles windows; a window counts for the steady profile when it lies
//    inside [t_from, t_to), for twelfth k when its centre lies in that twelfth; windows are
//    averaged weighted by their n_samples (bin by bin, skipping undefined values).
//  * snapshots: re-binned from /snapshots by the online profiles' rule
//    (physics/profile_accumulator.hpp: the bins, the window of a sample, the sums of a
//    sample in the observer's order, the means): y bins = ybins equal slabs of [0, H] (over the
//    whole annulus), shells = rbins equal shells of [R_i, R_o] (over the whole height); the bottom
//    wall at y_b(t) from bottom_height_at (engine/observers/run_observers.hpp), the observers'
//    function: the oscillation law, or the /controller log. nu, v_theta, v_theta/(Omega_top rho)
//    (NaN when Omega_top = 0), d and count as the accumulator defines them.
//    Without a window, every snapshot is one sample of one pool: the steady profile pools the
//    snapshots with t in [t_from, t_to), twelfth k those with t in it. With window T > 0 the
//    snapshots are grouped like the online profiles, by the accumulator's window_of; only
//    windows wholly inside the run's [t_start, t_end] count, and the windows are then averaged
//    exactly as the online ones (so with snapshot_dt = profile_dt and the same bins the windows
//    are /profiles' bit for bit).
//    Joint (y bin, shell) velocity profiles of the steady range (the paper's fig. wide_01, second
//    row: y profiles inside each cylindrical shell), pooled over its snapshots: a sphere's weight
//    in bin (iy, ir) is its volume in slab iy times its volume in shell ir over its volume (its
//    slab share times its shell share; the exact volume of the intersection differs only for the
//    spheres cut by both a plane and a cylinder), so that summed over the shells of a y bin the
//    weights are the sphere's volume in that slab and the joint profiles average to the y profile:
//      yr_vtheta, yr_vtheta_scaled  weighted means [ybins, rbins];
//      yr_weight  the weights' sum per snapshot (<d>^3; summed over ir: the y bins' solid volume);
//      yr_count   mean number of centres per snapshot in the bin.
// A mean over nothing is NaN in the result, where the run file has 0 (docs/run-file.md): v_theta
// and v_theta/(Omega_top rho) in a bin without particle volume, d in a bin without a centre (its
// count, 0, says so); in the steady and transient profiles, the written windows and the joint
// profiles alike. ProfileResult::windows keeps the run file's convention (bit for bit /profiles').
#include <cstdint>
#include <vector>

#include "checkpoints/h5.hpp"
#include "checkpoints/run_file.hpp"

namespace shearcell::analysis {

class RunInput;

struct ProfileSpec {
  double t_from = 0.0, t_to = 0.0;  // s: steady window
  int ybins = 10, rbins = 4;        // snapshots only
  double window = 0.0;              // snapshots only: s; > 0 groups snapshots into windows
  ProfileBinning binning = ProfileBinning::exact;  // snapshots only: how a sphere's volume is binned
};

struct ProfileResult {
  std::vector<double> y_edges, r_edges;
  ProfileWindow steady;                  // t_from/t_to/n_samples describe what was averaged
  std::vector<ProfileWindow> transient;  // 12, one per twelfth of the run (n_samples 0: none)
  std::int64_t steady_samples = 0;
  std::vector<ProfileWindow> windows;    // snapshots with a window: every whole window (as /profiles, 0 for a mean over nothing)
  // Snapshots only: the steady range's joint (y bin, shell) profiles, row-major [ybins][rbins].
  struct Joint {
    std::vector<double> vtheta, vtheta_scaled, weight, count;
  } joint;
};

ProfileResult online_profiles(const RunInput& run, const ProfileSpec& spec);
ProfileResult snapshot_profiles(const RunInput& run, const ProfileSpec& spec);
void write_profiles(h5::Group g, const ProfileResult& p);

}  // namespace shearcell::analysis
