#pragma once
// The observers that fill the run file (docs/run-file.md): the wall-collision log, the series, the online
// profiles and the snapshots. Each reads streamed copies or contact records only; the ones with
// running accumulators save and restore them with the checkpoint.
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "checkpoints/checkpoint_file.hpp"
#include "checkpoints/run_file.hpp"
#include "physics/profile_accumulator.hpp"
#include "engine/observers/observer.hpp"
#include "engine/scene/scene.hpp"
#include "engine/simulation/totals.hpp"

namespace shearcell {

class WallLogObserver final : public Observer {
 public:
  WallLogObserver(RunFileWriter& out, std::array<bool, 4> walls) : out_(out), walls_(walls) {}
  bool wants_wall(WallId w) const override { return walls_[static_cast<int>(w)]; }
  void on_wall_contact(const WallContact& c) override;
  // The y impulse the particles have put on the top wall (its glued spheres included) and on the
  // bottom wall since this observer was made, as positive numbers (the status lines' sigma_n).
  std::array<double, 2> normal_impulse() const { return normal_impulse_; }

 private:
  RunFileWriter& out_;
  std::array<bool, 4> walls_;
  std::array<double, 2> normal_impulse_{};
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

// The online profiles (docs/run-file.md): the windows of a ProfileAccumulator (its rule: bins, window
// of a sample, sums, means), sampled every `dt`, each written to /profiles when its last sample
// is in.
class ProfileObserver final : public Observer {
 public:
  // bottom(t): the bottom wall's position at time t (BottomMotion, physics/bottom_motion.hpp,
  // with the controller's steps so far).
  ProfileObserver(RunFileWriter& out, const Scene& scene, std::vector<double> y_edges, std::vector<double> r_edges,
                  double window, double dt, std::function<double(double)> bottom);
  double sample_interval() const override { return dt_; }
  void sample(double t, const SampleView& ps) override;
  // Writes the current window if it is complete at time t (a run ending on a window boundary).
  void close_complete_window(double t);
  // The accumulator's state as the checkpoint section "profiles" (one declaration for both; its
  // bins are the configuration's). load throws FileError naming the section or field.
  void save(CheckpointData& data) const;
  void load(const CheckpointData& data);
  // The section's declaration (docs and tests; its sums here of any number of bins).
  static const SectionDeclaration& checkpoint_section();

 private:
  RunFileWriter& out_;
  double dt_;
  std::function<double(double)> bottom_;
  ProfileAccumulator acc_;
};

// The stress-controlled wall's steps (/controller); it also tells the other observers where the
// wall is: from t_k on it moves from yb_k with velocity vb_k (controller_bottom_at of its last step,
// as the re-binning reads the /controller log).
class ControllerObserver final : public Observer {
 public:
  explicit ControllerObserver(RunFileWriter& out) : out_(out) {}
  void on_controller(const ControllerStep& s) override {
    out_.append_controller({s.t, s.yb, s.vb, s.sigma});
    set_last(s);
  }
  void set_last(const ControllerStep& s) { last_ = {s.t, s.yb, s.vb, s.sigma}; }
  double position(double t) const { return controller_bottom_at({&last_, 1}, t); }

 private:
  RunFileWriter& out_;
  ControllerRow last_;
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

// The bin edges of the online profiles for a scene and configuration (profile_edges of [0, H]
// and [R_i, R_o]).
std::vector<double> profile_y_edges(const Scene& scene, int bins);
std::vector<double> profile_r_edges(const Scene& scene, int bins);

// The profiles' view of a scene's cell.
ProfileCell profile_cell(const Scene& scene);


}  // namespace shearcell
