#pragma once
// The observers that fill the run file (SPEC §6): the wall-collision log, the series, the online
// profiles and the snapshots. Each reads streamed copies or contact records only; the ones with
// running accumulators save and restore them with the checkpoint.
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "checkpoints/checkpoint_file.hpp"
#include "checkpoints/run_file.hpp"
#include "engine/geometry/profile_grid.hpp"
#include "engine/observers/observer.hpp"
#include "engine/scene/scene.hpp"
#include "engine/simulation/totals.hpp"

namespace shearcell {

class WallLogObserver final : public Observer {
 public:
  WallLogObserver(RunFileWriter& out, std::array<bool, 4> walls) : out_(out), walls_(walls) {}
  bool wants_wall(WallId w) const override { return walls_[static_cast<int>(w)]; }
  void on_wall_contact(const WallContact& c) override;

 private:
  RunFileWriter& out_;
  std::array<bool, 4> walls_;
};

// Energies, angular momentum and the walls' running totals every `dt`.
class SeriesObserver final : public Observer {
 public:
  SeriesObserver(RunFileWriter& out, const Scene& scene, const Totals& totals, double dt,
                 std::function<double(double)> bottom)
      : out_(out), scene_(scene), totals_(totals), dt_(dt), bottom_(std::move(bottom)) {}
  double sample_interval() const override { return dt_; }
  void sample(double t, const SampleView& ps) override;

 private:
  RunFileWriter& out_;
  const Scene& scene_;
  const Totals& totals_;
  double dt_;
  std::function<double(double)> bottom_;
};

// Volume fraction (exact sphere volumes per bin), mean tangential velocity, mean diameter and
// counts per fixed y bin and radial shell, averaged over windows of `window` seconds sampled
// every `dt`. Bins span the cell at rest; a bin cut by the moving bottom counts only its part
// inside the cell at that instant.
class ProfileObserver final : public Observer {
 public:
  // bottom(t): the bottom wall's position at time t.
  ProfileObserver(RunFileWriter& out, const Scene& scene, std::vector<double> y_edges, std::vector<double> r_edges,
                  double window, double dt, std::function<double(double)> bottom);
  double sample_interval() const override { return dt_; }
  void sample(double t, const SampleView& ps) override;
  // Writes the current window if it is complete at time t (a run ending on a window boundary).
  void close_complete_window(double t);
  void save(CheckpointData& data) const;
  void load(const CheckpointData& data);

 private:
  struct Family {
    std::vector<double> nu, vol, vtheta, vscaled, dsum, count;
    std::vector<double> inside;  // samples at which the bin had volume inside the cell
    void resize(std::size_t n);
    void clear();
  };
  void emit();

  RunFileWriter& out_;
  const Scene& scene_;
  std::vector<double> y_edges_, r_edges_;
  double window_, dt_;
  std::function<double(double)> bottom_;
  std::int64_t window_index_ = -1;
  std::int64_t samples_ = 0;
  Family y_, r_;
  // The bins for the run's particles (built at the first sample) and one particle's volumes in them.
  std::unique_ptr<ProfileGrid> grid_;
  std::vector<BinVolume> in_y_, in_r_;
  std::vector<double> vy_, vr_;
  // One block of particles in sample(): the centre's height and distance from the axis, v_theta
  // and v_theta / (Omega_top rho); the volumes in two bins per family where that suffices.
  static constexpr std::size_t kBlock = 256;
  struct Motion {
    double y, rho, vtheta, scaled;
  };
  std::array<Motion, kBlock> block_{};
  std::array<TwoBins, kBlock> ty_{}, tr_{};
  std::array<bool, kBlock> two_{};
};

// The stress-controlled wall's steps (/controller); it also tells the other observers where the
// wall is: from t_k on it moves from yb_k with velocity vb_k.
class ControllerObserver final : public Observer {
 public:
  explicit ControllerObserver(RunFileWriter& out) : out_(out) {}
  void on_controller(const ControllerStep& s) override {
    out_.append_controller({s.t, s.yb, s.vb, s.sigma});
    last_ = s;
  }
  void set_last(const ControllerStep& s) { last_ = s; }
  double position(double t) const { return last_.yb + last_.vb * (t - last_.t); }

 private:
  RunFileWriter& out_;
  ControllerStep last_;
};

class SnapshotObserver final : public Observer {
 public:
  SnapshotObserver(RunFileWriter& out, double dt) : out_(out), dt_(dt) {}
  double sample_interval() const override { return dt_; }
  void sample(double t, const SampleView& ps) override;

 private:
  RunFileWriter& out_;
  double dt_;
};

// The bin edges of the online profiles for a scene and configuration.
std::vector<double> profile_y_edges(const Scene& scene, int bins);
std::vector<double> profile_r_edges(const Scene& scene, int bins);

}  // namespace shearcell
