#pragma once
// The profiles' one rule (docs/run-file.md), for the online profiles (engine/observers/run_observers.hpp)
// and the profiles re-binned from snapshots (analysis/snapshot_profiles.hpp) alike: the bins,
// the window a sample time belongs to, the sums of one sample and the means of a window.
//
// Per sample (the particles streamed to its time t, the bottom wall at y_b(t)): each sphere's
// exact volume in every y bin and radial shell it reaches (ProfileGrid; ProfileBinning::centre:
// its whole volume in its centre's bin), its tangential velocity
// v_theta = v . (y x rho^) = (v_x z - v_z x) / rho and v_theta / (Omega_top rho), weighted by that
// volume; the diameter and the count of the sphere whose centre is in the bin; the volume
// fraction = solid volume / the bin's volume inside the cell at t (the bottom wall at y_b cuts
// the y bins and shortens the shells; a bin wholly outside has none, and the sample does not
// count for its volume fraction). Per window (or pool of samples; none: every mean NaN):
//   nu             mean over the samples of the volume fraction (NaN: never inside the cell)
//   vtheta         sum of volume x v_theta / sum of volume (0: no volume, the run file's convention)
//   vtheta_scaled  the same for v_theta / (Omega_top rho); NaN in every bin when Omega_top = 0
//   d              sum of the centres' diameters / their number (0: no centre)
//   count          centres per sample
// HDF5- and Boost-free: it depends on core and physics only.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "core/vec.hpp"
#include "physics/profile_grid.hpp"
#include "physics/sphere_volume.hpp"
#include "physics/particle.hpp"

namespace shearcell {

// `bins` equal bins of [lo, hi]: edge k = lo + (hi - lo) k / bins, as the run files have always
// had them (the last edge is hi or within an ulp of it: (H n) / n is not always H).
std::vector<double> profile_edges(double lo, double hi, int bins);

// How a sphere's volume enters the bins: `exact`, its volume inside each bin it reaches (the
// online profiles, and the default); `centre`, its whole volume in the bin of its centre ("all
// particles are binned" as the paper counts them; a sphere across an edge is not split).
enum class ProfileBinning { exact, centre };

// What the profiles need of the Couette cell: the annulus R_i <= rho <= R_o, the top wall at
// y_top (the bottom's rest position is y = 0) and the top wall's angular velocity.
struct ProfileCell {
  double r_inner = 0.0, r_outer = 0.0;  // <d>
  double y_top = 0.0;                   // <d>
  double top_omega = 0.0;               // rad/s
};

// The means of one family of bins (y bins or radial shells) over a window or a pool of samples.
struct ProfileMeans {
  std::vector<double> nu, vtheta, vtheta_scaled, d, count;
};

struct ProfileWindowMeans {
  std::int64_t window = -1;         // index k of [k T, (k+1) T); -1 for a pool without windows
  double t_from = 0.0, t_to = 0.0;  // s: the window's edges
  std::int64_t samples = 0;
  ProfileMeans y, r;
};

class ProfileAccumulator {
 public:
  // Per-bin sums of one family over the current window's samples (what a checkpoint keeps).
  struct Sums {
    std::vector<double> nu;       // per-sample volume fractions
    std::vector<double> vol;      // solid volume
    std::vector<double> vtheta;   // volume x v_theta
    std::vector<double> vscaled;  // volume x v_theta / (Omega_top rho)
    std::vector<double> dsum;     // diameters of the centres
    std::vector<double> count;    // centres
    std::vector<double> inside;   // samples at which the bin had volume inside the cell
  };
  // What a sample's sums need of one particle: its centre's height and distance from the axis,
  // v_theta and v_theta / (Omega_top rho).
  struct Motion {
    double y, rho, vtheta, scaled;
  };

  // Edges ascending (fewer than two: no bins of that family); window T > 0 in s (a pool of
  // samples without windows may give any).
  ProfileAccumulator(std::vector<double> y_edges, std::vector<double> r_edges, const ProfileCell& cell, double window,
                     ProfileBinning binning = ProfileBinning::exact);
  ProfileBinning binning() const { return binning_; }

  const std::vector<double>& y_edges() const { return y_edges_; }
  const std::vector<double>& r_edges() const { return r_edges_; }

  // ---- windows
  // The window of a sample at time t >= 0: window k = [k T, (k+1) T) holds the t with
  // floor(t / T (1 + 1e-12)) = k. Sample times are k dt, computed as k * dt; with T a multiple
  // m dt (T and dt each the double nearest a decimal value, say) the computed t / T is within
  // ~4 ulp of k / m, so the factor puts a sample on an edge, or within round-off below or above
  // it, into the window that starts there, and a sample that is not on an edge lies at least
  // 1/m below it (relative 1/k > 1e-12 for any run of fewer than 10^12 samples): exact. The
  // factor is relative so that it stays above the round-off at any t, where an absolute margin
  // (floor(t / T + 1e-9)) fails once t / T exceeds ~10^7.
  static std::int64_t window_of(double t, double window) {
    return static_cast<std::int64_t>(std::floor(t / window * (1.0 + 1e-12)));
  }
  std::int64_t window_of(double t) const { return window_of(t, window_); }
  double window_from(std::int64_t k) const { return static_cast<double>(k) * window_; }
  double window_to(std::int64_t k) const { return window_from(k) + window_; }

  std::int64_t window() const { return window_index_; }
  std::int64_t samples() const { return samples_; }
  // Makes the window of a sample at time t the current one. When that is another window, the
  // sums start empty, and the means of the window left are returned if it had samples.
  std::optional<ProfileWindowMeans> enter(double t);
  // The current window's means if it has samples; the sums start empty for the next window.
  std::optional<ProfileWindowMeans> close();
  // Whether a run sampled every dt up to time t has taken the current window's last sample:
  // the next sample, at t + dt at the latest, belongs to a later window.
  bool sampled_to_end(double t, double dt) const { return window_of(t + dt) != window_index_; }

  // ---- samples
  // The bins for spheres of these radii (built by the first add() otherwise, from its particles;
  // copies of this accumulator share them).
  void use_radii(std::span<const double> radii);
  const ProfileGrid* grid() const { return grid_.get(); }
  // A particle's motion for the sums (Motion), with the centre c and velocity v at the sample's time.
  Motion motion(const Vec3& c, const Vec3& v) const {
    const double rho = axis_distance(c);
    const double vtheta = rho > 0.0 ? (v.x() * c.z() - v.z() * c.x()) / rho : 0.0;
    const double scaled = omega_ == 0.0 ? std::numeric_limits<double>::quiet_NaN()
                          : rho > 0.0   ? vtheta / (omega_ * rho)
                                        : 0.0;
    return {c.y(), rho, vtheta, scaled};
  }
  // Adds a sample to the current sums: every particle streamed to time t (p.position_at(t); a
  // particle stored at p.t = t is at p.r), the bottom wall at yb.
  void add(double t, double yb, std::span<const Particle> stored);

  // The means of the samples added since the sums last started empty.
  ProfileWindowMeans means() const;

  const Sums& y_sums() const { return y_; }
  const Sums& r_sums() const { return r_; }
  // The state a checkpoint kept: the window, its samples and sums (bins as the edges give).
  void restore(std::int64_t window, std::int64_t samples, Sums y, Sums r);

 private:
  static void clear(Sums& s, std::size_t bins);
  void start(std::int64_t window);
  ProfileMeans means_of(const Sums& s) const;

  std::vector<double> y_edges_, r_edges_;
  double area_, y_top_, omega_, window_;
  ProfileBinning binning_ = ProfileBinning::exact;
  std::int64_t window_index_ = -1;
  std::int64_t samples_ = 0;
  Sums y_, r_;
  // The bins for the run's particles and one particle's volumes in them.
  std::shared_ptr<const ProfileGrid> grid_;
  std::vector<BinVolume> in_y_, in_r_;
  std::vector<double> vy_, vr_;  // one sample's solid volume per bin
  // One block of particles in add(): their motion, and their volumes in two bins per family
  // where that suffices.
  static constexpr std::size_t kBlock = 256;
  std::array<Motion, kBlock> block_{};
  std::array<TwoBins, kBlock> ty_{}, tr_{};
  std::array<bool, kBlock> two_{};
};

}  // namespace shearcell
