#include "engine/app/initial_from_run.hpp"

#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "checkpoints/checkpoint_file.hpp"
#include "checkpoints/h5.hpp"
#include "checkpoints/run_file.hpp"
#include "engine/app/state_io.hpp"
#include "core/error.hpp"
#include "core/rng.hpp"
#include "physics/contact_functions.hpp"
#include "engine/init/glued_placement.hpp"
#include "engine/init/initial_state.hpp"
#include "engine/scene/scene.hpp"
#include "physics/glued_particles.hpp"

namespace shearcell {

namespace fs = std::filesystem;

namespace {

// The source's free particles at its time, with what the mapping needs of its cell.
struct Source {
  fs::path file;      // the checkpoint or run file read
  int snapshot = -1;  // the run file's snapshot used (-1: a checkpoint)
  Config config;
  double time = 0.0;
  std::vector<double> d;
  std::vector<Vec3> r, v, w;
  std::vector<GluedParticle> glued;
  double bottom = 0.0;  // the bottom wall's height at `time` (Couette)
};

std::string show(double x) {
  std::ostringstream os;
  os.precision(17);
  os << x;
  return os.str();
}

bool is_checkpoint_file(const fs::path& file) {
  const h5::File f = h5::File::open_read(file);
  return f.root().has_attr("kind") && f.root().attr_string("kind") == "shearcell checkpoint";
}

Source from_checkpoint(const fs::path& file, const CheckpointData& data) {
  Source s;
  s.file = file;
  s.config = parse_config_text(data.config, {});
  const EngineState state = load_engine_state(data);
  s.time = state.time;
  for (const Particle& p : state.particles) {
    s.d.push_back(2.0 * p.radius);
    s.r.push_back(p.position_at(state.time));
    s.v.push_back(p.v);
    s.w.push_back(p.w);
  }
  s.glued = state.glued;
  const Scene scene = make_scene(s.config, s.d);
  s.bottom = scene.bottom_at(s.time);
  if (s.config.bottom.mode == BottomMode::stress) {
    const ControllerState& k = state.controller;
    s.bottom = k.steps == 0 ? k.y : k.y + k.v * (s.time - (k.origin + static_cast<double>(k.steps - 1) * scene.dtau));
  }
  return s;
}

Source from_run_file(const fs::path& file, int snapshot, const std::string& label) {
  const RunFileReader reader(file);
  const std::uint64_t count = reader.lengths().snapshots;
  if (count == 0)
    throw InputError(label + ": the run file has no snapshots (its output.snapshot_dt was 0); name its run "
                               "directory to start from its newest checkpoint");
  if (snapshot >= 0 && static_cast<std::uint64_t>(snapshot) >= count)
    throw InputError(label + ": init.snapshot = " + std::to_string(snapshot) + " but the run file has " +
                     std::to_string(count) + " snapshots (0 to " + std::to_string(count - 1) + ", -1 = the last)");
  Source s;
  s.file = file;
  s.snapshot = snapshot >= 0 ? snapshot : static_cast<int>(count - 1);
  s.config = parse_config_text(reader.header().config, {});
  const Snapshot snap = reader.snapshot(static_cast<std::uint64_t>(s.snapshot));
  s.time = snap.t;
  s.d = reader.snapshot_diameters();
  const std::size_t n = s.d.size();
  if (snap.r.size() != 3 * n || snap.v.size() != 3 * n || snap.w.size() != 3 * n)
    throw FileError(label + ": snapshot " + std::to_string(s.snapshot) + " does not hold " + std::to_string(n) +
                    " particles");
  for (std::size_t i = 0; i < n; ++i) {
    s.r.emplace_back(snap.r[3 * i], snap.r[3 * i + 1], snap.r[3 * i + 2]);
    s.v.emplace_back(snap.v[3 * i], snap.v[3 * i + 1], snap.v[3 * i + 2]);
    s.w.emplace_back(snap.w[3 * i], snap.w[3 * i + 1], snap.w[3 * i + 2]);
  }
  const GluedParticles g = reader.glued();
  for (std::size_t k = 0; k < g.d.size(); ++k) s.glued.push_back({Vec3(g.x[k], g.y[k], g.z[k]), 0.5 * g.d[k]});
  s.bottom = make_scene(s.config, s.d).bottom_at(s.time);
  if (s.config.bottom.mode == BottomMode::stress) s.bottom = controller_bottom_at(reader.controller(), s.time);
  return s;
}

Source read_source(const Config& config, const std::string& label) {
  const fs::path from(config.init.from);
  std::error_code ec;
  // A snapshot index names a run file's snapshot: with a run directory or a checkpoint it would be
  // ignored, so it is refused.
  const auto no_snapshot_index = [&] {
    if (config.init.snapshot >= 0)
      throw InputError(label + ": init.snapshot = " + std::to_string(config.init.snapshot) +
                       " applies to a run file (DIR/run.h5), not to a run directory or checkpoint");
  };
  if (fs::is_directory(from, ec)) {
    no_snapshot_index();
    if (!fs::exists(from / "run.h5", ec)) throw FileError(label + ": no run here (no run.h5)");
    const LoadedCheckpoint ck = CheckpointStore(from).load_newest_valid();
    return from_checkpoint(ck.entry.path, ck.data);
  }
  if (!fs::exists(from, ec)) throw FileError(label + ": no such run directory or file");
  if (is_checkpoint_file(from)) {
    no_snapshot_index();
    return from_checkpoint(from, read_checkpoint_file(from));
  }
  return from_run_file(from, config.init.snapshot, label);
}

// The source must be a state of this configuration's cell and particle number.
void check_fits(const Source& s, const Config& c, const Scene& source_scene, const Scene& scene,
                const std::string& label) {
  if (s.config.cell.geometry != c.cell.geometry)
    throw InputError(label + ": a " + std::string(geometry_name(s.config.cell.geometry)) +
                     " run; cell.geometry = " + std::string(geometry_name(c.cell.geometry)));
  if (static_cast<int>(s.d.size()) != c.particles.n)
    throw InputError(label + ": holds " + std::to_string(s.d.size()) + " particles; particles.n = " +
                     std::to_string(c.particles.n) + " (set it to " + std::to_string(s.d.size()) + ")");
  if (c.cell.geometry == Geometry::periodic) {
    if (source_scene.box != scene.box)
      throw InputError(label + ": its periodic box (" + show(source_scene.box.x()) + ", " +
                       show(source_scene.box.y()) + ", " + show(source_scene.box.z()) +
                       ") differs from this run's (" + show(scene.box.x()) + ", " + show(scene.box.y()) + ", " +
                       show(scene.box.z()) + "): a periodic state is not resized");
    return;
  }
  if (s.config.cell.r_inner != c.cell.r_inner || s.config.cell.r_outer != c.cell.r_outer)
    throw InputError(label + ": its cell has R_i = " + show(s.config.cell.r_inner) + ", R_o = " +
                     show(s.config.cell.r_outer) + "; cell.r_inner = " + show(c.cell.r_inner) +
                     ", cell.r_outer = " + show(c.cell.r_outer) + " (only the height may change)");
}

// A compression relaxes in steps of at most this fraction of the source's height, so that each
// relaxation starts from small overlaps and the particles move little beyond the affine map.
constexpr double kCompressionStep = 0.02;

void relax_stage(const Scene& scene, const std::vector<double>& d, std::vector<Vec3>& r,
                 std::vector<Obstacle> obstacles, const std::string& label) {
  try {
    relax_positions(scene, d, r, std::move(obstacles));
  } catch (const InputError& e) {
    throw InputError(label + ": " + e.what());
  }
}

}  // namespace

StateFromRun state_from_run(const Config& config) {
  const std::string label = "init.from = " + config.init.from;
  // Every message names the source (a file's own errors, and the source's stored configuration
  // if this program cannot read it).
  const auto named = [&](const std::exception& e) {
    const std::string what = e.what();
    return what.rfind(label, 0) == 0 ? what : label + ": " + what;
  };
  Source src;
  try {
    src = read_source(config, label);
  } catch (const FileError& e) {
    throw FileError(named(e));
  } catch (const InputError& e) {
    throw InputError(named(e));
  }
  const Scene source_scene = make_scene(src.config, src.d);
  const Scene scene = make_scene(config, src.d);
  check_fits(src, config, source_scene, scene, label);

  StateFromRun out;
  out.config = config;
  out.config.init.from = fs::absolute(src.file).lexically_normal().string();
  out.config.init.snapshot = src.snapshot;
  EngineState& st = out.state;
  st.time = config.run.start_time;
  Rng rng(config.run.seed);
  std::vector<Vec3> r = src.r;

  if (config.cell.geometry == Geometry::periodic) {
    for (Vec3& p : r)
      for (int k = 0; k < 3; ++k) p[k] -= scene.box[k] * std::floor(p[k] / scene.box[k]);
  } else {
    bool relax = false;
    if (scene.glued > 0) {
      if (src.glued.size() == static_cast<std::size_t>(scene.glued)) {
        // The source's glued particles where they were at its time, on this run's top wall.
        const GluedPath from{source_scene.top_omega}, to{scene.top_omega};
        for (const GluedParticle& g : src.glued) {
          Vec3 c = from.centre(g.c0, src.time);
          relax = relax || c.y() != scene.y_top || to.angle(st.time) != 0.0;
          c.y() = scene.y_top;
          st.glued.push_back({to.origin(c, st.time), g.radius});
        }
      } else {
        st.glued = place_glued_particles(config, scene, rng);
        relax = true;
      }
    }
    // The glued spheres on a top wall at y_top, where they are at the start.
    const auto glued_obstacles = [&](double y_top) {
      std::vector<Obstacle> obstacles;
      for (const GluedParticle& g : st.glued) {
        Vec3 c = GluedPath{scene.top_omega}.centre(g.c0, st.time);
        c.y() = y_top;
        obstacles.push_back({c, g.radius});
      }
      return obstacles;
    };
    // Heights above the bottom wall scaled from the source's cell to this one.
    const double yb0 = src.bottom, yt0 = source_scene.y_top;
    const double yb1 = scene.y_bottom_start, yt1 = scene.y_top;
    if (yb0 != yb1 || yt0 != yt1) {
      const double h0 = yt0 - yb0, h1 = yt1 - yb1;
      const int stages = h1 < h0 ? static_cast<int>(std::ceil((h0 - h1) / h0 / kCompressionStep)) : 1;
      for (int k = 1; k <= stages; ++k) {
        // Stage k: the cell [yb1, yb1 + h], the heights above the bottom scaled from the previous stage.
        const double h_before = k == 1 ? h0 : h0 + (h1 - h0) * (k - 1) / stages;
        const double h = k == stages ? h1 : h0 + (h1 - h0) * k / stages;
        const double base = k == 1 ? yb0 : yb1;
        for (Vec3& p : r) p.y() = yb1 + (p.y() - base) * (h / h_before);
        if (k == stages) break;
        Scene stage = scene;
        stage.height = h;
        stage.y_top = yb1 + h;
        relax_stage(stage, src.d, r, glued_obstacles(stage.y_top), label);
      }
      relax = true;
    }
    if (relax) relax_stage(scene, src.d, r, glued_obstacles(scene.y_top), label);
  }
  st.particles.reserve(r.size());
  for (std::size_t i = 0; i < r.size(); ++i) {
    Particle p = Particle::sphere(src.d[i], r[i], src.v[i], src.w[i]);
    p.t = st.time;
    st.particles.push_back(p);
  }
  st.totals.measure_from = st.time;
  st.controller.origin = st.time;
  st.rng_state = rng.state();
  return out;
}

}  // namespace shearcell
