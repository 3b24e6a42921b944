#include "engine/app/commands.hpp"

#include <filesystem>
#include <iostream>

#include "checkpoints/checkpoint_file.hpp"
#include "checkpoints/h5.hpp"
#include "checkpoints/run_file.hpp"
#include "engine/app/run_driver.hpp"
#include "engine/app/state_io.hpp"
#include "core/error.hpp"
#include "core/json.hpp"
#include "core/text.hpp"
#include "engine/scene/config.hpp"

namespace fs = std::filesystem;

namespace shearcell {

int command_keys(std::ostream& out, bool json) {
  if (!json) {
    print_keys(out);
    return 0;
  }
  Json keys = Json::array();
  for (const KeyInfo& k : config_keys())
    keys.push_back({{"name", k.name},
                    {"unit", k.unit},
                    {"default", k.default_value},
                    {"range", k.range},
                    {"description", k.description}});
  out << json_text({{"program_version", SHEARCELL_VERSION}, {"keys", keys}}) << "\n";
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
    out << ini << "\n# derived (not a key): wall_period = " << shortest_text(tw) << " s (" << tw_what << ")\n";
    return 0;
  }
  Json values = Json::object();
  for (const auto& [name, value] : config_values(config)) values[name] = value;
  const Json derived = {{"wall_period", {{"value", tw}, {"unit", "s"}, {"description", tw_what}}}};
  out << json_text({{"program_version", SHEARCELL_VERSION},
                    {"files", files},
                    {"config", values},
                    {"derived", derived},
                    {"ini", ini}})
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
  Json o = {{"file", file.string()},
            {"format_version", run_file_format_version},
            {"program_version", h.program_version},
            {"geometry", h.geometry},
            {"particles", h.n_particles},
            {"t_start", h.t_start},
            {"time", h.t_end},
            {"wall_log_length", lengths.walls},
            {"series_length", lengths.series},
            {"profile_windows", lengths.profiles},
            {"snapshots", lengths.snapshots},
            {"controller_length", lengths.controller}};
  // Event counts and the virial come from the newest usable checkpoint of the run directory.
  const Config config = parse_config_text(h.config, {});
  try {
    const LoadedCheckpoint ck = CheckpointStore(file.parent_path(), config.run.checkpoint_keep).load_newest_valid();
    const EngineState s = load_engine_state(ck.data);
    const Totals& t = s.totals;
    o["checkpoint_time"] = s.time;
    o["events"] = {{"pair", t.pair_collisions},
                   {"wall_top", t.wall_collisions[0]},
                   {"wall_bottom", t.wall_collisions[1]},
                   {"wall_inner", t.wall_collisions[2]},
                   {"wall_outer", t.wall_collisions[3]},
                   {"glued", t.glued_collisions},
                   {"cell", t.cell_crossings},
                   {"stale", t.stale_events},
                   {"total", t.events}};
    o["collisions"] = t.collisions();
    if (h.geometry == "periodic" && t.ke_integral > 0.0) {
      const double volume = h.box[0] * h.box[1] * h.box[2];
      const double elapsed = s.time - t.measure_from;
      o["compressibility"] = 1.0 + t.virial / (2.0 * t.ke_integral);
      o["pressure"] = (2.0 / 3.0 * t.ke_integral + t.virial / 3.0) / (elapsed * volume);
    }
  } catch (const FileError& e) {
    o["checkpoint_error"] = e.what();
  }
  if (json) {
    out << json_text(o) << "\n";
  } else {
    out << "run file   " << file.string() << " (format " << run_file_format_version << ", shearcell "
        << h.program_version << ")\n";
    out << "summary    " << json_text(o) << "\n";
    out << "configuration:\n" << h.config;
  }
  return 0;
}

}  // namespace shearcell
