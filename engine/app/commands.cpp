#include "engine/app/commands.hpp"

#include <charconv>
#include <filesystem>
#include <iostream>

#include "checkpoints/checkpoint_file.hpp"
#include "checkpoints/h5.hpp"
#include "checkpoints/run_file.hpp"
#include "engine/app/run_driver.hpp"
#include "engine/app/state_io.hpp"
#include "core/error.hpp"
#include "core/json.hpp"
#include "engine/scene/config.hpp"

namespace fs = std::filesystem;

namespace shearcell {

namespace {

std::string shortest(double x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

}  // namespace

int command_keys(std::ostream& out, bool json) {
  if (!json) {
    print_keys(out);
    return 0;
  }
  std::vector<JsonObject> keys;
  for (const KeyInfo& k : config_keys())
    keys.push_back(JsonObject()
                       .add("name", k.name)
                       .add("unit", k.unit)
                       .add("default", k.default_value)
                       .add("range", k.range)
                       .add("description", k.description));
  out << JsonObject().add("program_version", SHEARCELL_VERSION).add("keys", keys).str() << "\n";
  return 0;
}

int command_config(const std::string& config_path, const std::vector<std::string>& overrides, bool json,
                   std::ostream& out) {
  std::vector<std::string> files;
  const Config config = load_config(config_path, overrides, &files);
  const std::string ini = to_ini(config);
  const double tw = config.wall_period();
  const char* tw_what = "T_w = 2 pi / bottom.angular_frequency, the unit of the derived intervals";
  if (!json) {
    out << ini << "\n# derived (not a key): wall_period = " << shortest(tw) << " s (" << tw_what << ")\n";
    return 0;
  }
  JsonObject values;
  for (const auto& [name, value] : config_values(config)) values.add(name, value);
  JsonObject derived;
  derived.add("wall_period", JsonObject().add("value", tw).add("unit", "s").add("description", tw_what));
  out << JsonObject()
             .add("program_version", SHEARCELL_VERSION)
             .add("files", files)
             .add("config", values)
             .add("derived", derived)
             .add("ini", ini)
             .str()
      << "\n";
  return 0;
}

int command_run(const RunOptions& o) { return start_run(o); }
int command_resume(const RunOptions& o) {
  // A checkpoint written by a newer shearcell is not damage: refuse it, rather than fall back to an
  // older checkpoint or to the start, which would throw away what the newer program computed.
  for (const CheckpointEntry& e : CheckpointStore(o.out_dir, 1).list()) {
    std::int64_t version = 0;
    try {
      const h5::File f = h5::File::open_read(e.path);
      if (!f.root().has_attr("format_version")) continue;
      version = f.root().attr_int64("format_version");
    } catch (const FileError&) {
      continue;  // unreadable or damaged: the resume's own fallback handles it
    }
    if (version > checkpoint_format_version)
      throw FileError(e.path.string() + ": checkpoint format version " + std::to_string(version) +
                      " is newer than this program supports (" + std::to_string(checkpoint_format_version) +
                      "); resume with the shearcell that wrote it");
  }
  return resume_run(o);
}

int command_info(const std::string& path, bool json, std::ostream& out) {
  fs::path file(path);
  std::error_code ec;
  if (fs::is_directory(file, ec)) file /= "run.h5";
  const RunFileReader reader(file);
  const RunHeader& h = reader.header();
  const RunLengths lengths = reader.lengths();
  JsonObject o;
  o.add("file", file.string())
      .add("format_version", run_file_format_version)
      .add("program_version", h.program_version)
      .add("geometry", h.geometry)
      .add("particles", h.n_particles)
      .add("t_start", h.t_start)
      .add("time", h.t_end)
      .add("wall_log_length", static_cast<unsigned long long>(lengths.walls))
      .add("series_length", static_cast<unsigned long long>(lengths.series))
      .add("profile_windows", static_cast<unsigned long long>(lengths.profiles))
      .add("snapshots", static_cast<unsigned long long>(lengths.snapshots))
      .add("controller_length", static_cast<unsigned long long>(lengths.controller));
  // Event counts and the virial come from the newest usable checkpoint of the run directory.
  const Config config = parse_config_text(h.config, {});
  try {
    const LoadedCheckpoint ck = CheckpointStore(file.parent_path(), config.run.checkpoint_keep).load_newest_valid();
    const EngineState s = load_engine_state(ck.data);
    const Totals& t = s.totals;
    JsonObject events;
    events.add("pair", static_cast<unsigned long long>(t.pair_collisions))
        .add("wall_top", static_cast<unsigned long long>(t.wall_collisions[0]))
        .add("wall_bottom", static_cast<unsigned long long>(t.wall_collisions[1]))
        .add("wall_inner", static_cast<unsigned long long>(t.wall_collisions[2]))
        .add("wall_outer", static_cast<unsigned long long>(t.wall_collisions[3]))
        .add("glued", static_cast<unsigned long long>(t.glued_collisions))
        .add("cell", static_cast<unsigned long long>(t.cell_crossings))
        .add("stale", static_cast<unsigned long long>(t.stale_events))
        .add("total", static_cast<unsigned long long>(t.events));
    o.add("checkpoint_time", s.time)
        .add("events", events)
        .add("collisions", static_cast<unsigned long long>(t.collisions()));
    if (h.geometry == "periodic" && t.ke_integral > 0.0) {
      const double volume = h.box[0] * h.box[1] * h.box[2];
      const double elapsed = s.time - t.measure_from;
      o.add("compressibility", 1.0 + t.virial / (2.0 * t.ke_integral))
          .add("pressure", (2.0 / 3.0 * t.ke_integral + t.virial / 3.0) / (elapsed * volume));
    }
  } catch (const FileError& e) {
    o.add("checkpoint_error", e.what());
  }
  if (json) {
    out << o.str() << "\n";
  } else {
    out << "run file   " << file.string() << " (format " << run_file_format_version << ", shearcell "
        << h.program_version << ")\n";
    out << "summary    " << o.str() << "\n";
    out << "configuration:\n" << h.config;
  }
  return 0;
}

}  // namespace shearcell
