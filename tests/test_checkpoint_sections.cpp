// Checkpoint sections (docs/checkpoints.md): the checkpoints of shearcell 0.1.0 (format 1,
// tests/data/checkpoints-0.1.0) are read through the format-1 converter, resume to what 0.1.0's
// resume wrote bit for bit, and convert to exactly what this build writes of the same state; a
// section of another version, or a field of the wrong size or of a value no run gives, is refused
// with one FileError line; the documented sections are the declared ones.
#include <gtest/gtest.h>

#include <hdf5.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "checkpoints/checkpoint_file.hpp"
#include "checkpoints/run_file.hpp"
#include "engine/app/state_io.hpp"
#include "core/error.hpp"
#include "engine/observers/run_observers.hpp"
#include "engine/scene/config.hpp"
#include "engine/simulation/simulation.hpp"
#include "tests/support/programs.hpp"
#include "tests/support/scratch.hpp"

namespace fs = std::filesystem;
using namespace shearcell;
using shearcell::testing::run_command;

namespace {

const fs::path fixtures = fs::path(SHEARCELL_SOURCE_DIR) / "tests" / "data" / "checkpoints-0.1.0";
const char* const scenes[] = {"couette", "periodic"};

fs::path test_dir() { return shearcell::testing::per_test_dir("shearcell_test_checkpoint_sections"); }

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void gunzip(const fs::path& from, const fs::path& to) {
  const auto r = run_command("gzip -dc '" + from.string() + "' > '" + to.string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
}

template <class F> std::string file_error(F&& f) {
  try {
    f();
  } catch (const FileError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected a FileError, got: " << e.what();
    return {};
  }
  ADD_FAILURE() << "expected a FileError, nothing was thrown";
  return {};
}

// A copy of the fixture run directory of `scene` as 0.1.0 left it at t = 0.1 s: run.h5 and its
// checkpoint ckpt-000002.h5 (format 1).
fs::path fixture_run(const std::string& scene, const fs::path& into) {
  const fs::path dir = into / scene;
  fs::create_directories(dir / "checkpoints");
  gunzip(fixtures / scene / "ckpt-000002.h5.gz", dir / "checkpoints" / "ckpt-000002.h5");
  gunzip(fixtures / scene / "run.h5.gz", dir / "run.h5");
  return dir;
}

CheckpointData fixture_checkpoint(const std::string& scene) {
  // Unpacked beside, not inside, the test's own directory (which test_dir() may clear).
  const fs::path file = shearcell::testing::scratch_path("checkpoint_sections", "fixture-" + scene + ".h5");
  gunzip(fixtures / scene / "ckpt-000002.h5.gz", file);
  return read_checkpoint_file(file);
}

// ----------------------------------------------------------------------------- comparing

template <class T> bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

template <class T>
void expect_same_arrays(const std::map<std::string, std::vector<T>>& a, const std::map<std::string, std::vector<T>>& b,
                        const std::string& what) {
  std::set<std::string> names;
  for (const auto& [n, v] : a) names.insert(n);
  for (const auto& [n, v] : b) names.insert(n);
  for (const std::string& n : names) {
    const auto ia = a.find(n), ib = b.find(n);
    if (ia == a.end() || ib == b.end()) {
      ADD_FAILURE() << what << ": '" << n << "' only in the " << (ia == a.end() ? "second" : "first");
      continue;
    }
    EXPECT_TRUE(same_bits(ia->second, ib->second)) << what << ": '" << n << "' differs";
  }
}

// Equal bit for bit (NaN included): what operator== says but for NaN, which it calls unequal.
void expect_same_checkpoint(const CheckpointData& a, const CheckpointData& b, const std::string& what) {
  EXPECT_EQ(a.format_version, b.format_version) << what;
  EXPECT_TRUE(same_bits(std::vector<double>{a.t}, std::vector<double>{b.t})) << what << ": t";
  EXPECT_EQ(a.config, b.config) << what;
  EXPECT_EQ(a.run_lengths, b.run_lengths) << what;
  EXPECT_EQ(a.sections, b.sections) << what;
  expect_same_arrays(a.f64, b.f64, what);
  expect_same_arrays(a.i64, b.i64, what);
  expect_same_arrays(a.u64, b.u64, what);
  EXPECT_EQ(a.strings, b.strings) << what;
}

// Every object of an HDF5 file, by path: datasets with their type and bytes, groups, and the
// attributes of each (numbers as bytes, strings as text).
struct H5Contents {
  std::map<std::string, std::string> objects;  // path -> "dataset <type size> <bytes>" or "group"
  std::map<std::string, std::string> attributes;  // path@name -> value
};

std::string attribute_value(hid_t attr) {
  const hid_t type = H5Aget_type(attr), space = H5Aget_space(attr);
  std::string out;
  if (H5Tget_class(type) == H5T_STRING) {
    const hid_t mem = H5Tcopy(H5T_C_S1);
    if (H5Tis_variable_str(type) > 0) {
      H5Tset_size(mem, H5T_VARIABLE);
      char* s = nullptr;
      H5Aread(attr, mem, &s);
      out = s ? s : "";
      H5free_memory(s);
    } else {
      const std::size_t n = H5Tget_size(type);
      H5Tset_size(mem, n);
      std::string s(n, '\0');
      H5Aread(attr, mem, s.data());
      out = s;
    }
    H5Tclose(mem);
  } else {
    const hid_t mem = H5Tget_native_type(type, H5T_DIR_ASCEND);
    out.resize(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)) * H5Tget_size(mem));
    H5Aread(attr, mem, out.data());
    H5Tclose(mem);
  }
  H5Sclose(space);
  H5Tclose(type);
  return out;
}

herr_t visit_attribute(hid_t loc, const char* name, const H5A_info_t*, void* data) {
  auto* out = static_cast<std::pair<H5Contents*, std::string>*>(data);
  const hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
  out->first->attributes[out->second + "@" + name] = attribute_value(a);
  H5Aclose(a);
  return 0;
}

herr_t visit_object(hid_t root, const char* name, const H5O_info_t* info, void* data) {
  auto* c = static_cast<H5Contents*>(data);
  const hid_t o = H5Oopen(root, name, H5P_DEFAULT);
  std::pair<H5Contents*, std::string> where{c, name};
  H5Aiterate2(o, H5_INDEX_NAME, H5_ITER_INC, nullptr, visit_attribute, &where);
  if (info->type == H5O_TYPE_DATASET) {
    const hid_t type = H5Dget_type(o), space = H5Dget_space(o);
    const hid_t mem = H5Tget_native_type(type, H5T_DIR_ASCEND);
    std::string bytes(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)) * H5Tget_size(mem), '\0');
    if (!bytes.empty()) H5Dread(o, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data());
    c->objects[name] = "dataset " + std::to_string(H5Tget_class(type)) + "/" + std::to_string(H5Tget_size(type)) +
                       " " + bytes;
    H5Tclose(mem);
    H5Sclose(space);
    H5Tclose(type);
  } else {
    c->objects[name] = "group";
  }
  H5Oclose(o);
  return 0;
}

H5Contents contents(const fs::path& file) {
  H5Contents c;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0) << file;
  if (f < 0) return c;
  H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_INC, visit_object, &c, H5O_INFO_BASIC);
  H5Fclose(f);
  return c;
}

void expect_same_file(const fs::path& a, const fs::path& b) {
  const H5Contents ca = contents(a), cb = contents(b);
  ASSERT_FALSE(ca.objects.empty()) << a;
  for (const auto m : {&H5Contents::objects, &H5Contents::attributes}) {
    const auto &x = ca.*m, &y = cb.*m;
    for (const auto& [k, v] : x) {
      const auto it = y.find(k);
      if (it == y.end()) ADD_FAILURE() << k << ": only in " << a;
      else EXPECT_TRUE(v == it->second) << k << " differs: " << a << " vs " << b;
    }
    for (const auto& [k, v] : y)
      if (!x.count(k)) ADD_FAILURE() << k << ": only in " << b;
  }
}

// ----------------------------------------------------------------------------- sections

std::vector<const SectionDeclaration*> all_sections() {
  std::vector<const SectionDeclaration*> s = engine_state_sections();
  s.push_back(&ProfileObserver::checkpoint_section());
  return s;
}

// The array names a checkpoint of these sections holds.
std::set<std::string> declared_keys(const std::set<std::string>& sections) {
  std::set<std::string> keys;
  for (const SectionDeclaration* s : all_sections())
    if (sections.count(s->name()))
      for (const FieldInfo& f : s->fields()) keys.insert(s->key(f.name));
  return keys;
}

std::set<std::string> stored_keys(const CheckpointData& d) {
  std::set<std::string> keys;
  for (const auto& [n, v] : d.f64) keys.insert(n);
  for (const auto& [n, v] : d.i64) keys.insert(n);
  for (const auto& [n, v] : d.u64) keys.insert(n);
  return keys;
}

std::set<std::string> section_names(const CheckpointData& d) {
  std::set<std::string> names;
  for (const auto& [n, v] : d.sections) names.insert(n);
  return names;
}

// What this build writes of the state a checkpoint holds: the engine's sections from a simulation
// built on it and the profiles' from a profile observer given it, as a run's checkpoint does.
CheckpointData written_by_this_build(const CheckpointData& from, const fs::path& scratch) {
  CheckpointData d;
  d.t = from.t;
  d.config = from.config;
  d.run_lengths = from.run_lengths;
  const Config config = parse_config_text(from.config, {});
  Simulation sim(config, load_engine_state(from));
  sim.release_rebuildable();
  store_engine_state(sim, d);
  const Scene& s = sim.scene();
  if (s.geometry == Geometry::couette) {
    RunLayout layout;
    layout.y_edges = profile_y_edges(s, config.output.ybins);
    layout.r_edges = profile_r_edges(s, config.output.rbins);
    RunFileWriter writer = RunFileWriter::create(scratch / "profiles.h5", RunHeader{}, layout);
    ProfileObserver profiles(writer, s, layout.y_edges, layout.r_edges, config.output.profile_window,
                             config.output.profile_dt, [](double) { return 0.0; });
    profiles.load(from);
    profiles.save(d);
    writer.close();
  }
  return d;
}

}  // namespace

// ----------------------------------------------------------------------------- format 1

TEST(Format1, FixturesAreFormat1AndConvertToEverySectionOfThisBuild) {
  for (const std::string scene : scenes) {
    SCOPED_TRACE(scene);
    const CheckpointData v1 = fixture_checkpoint(scene);
    EXPECT_EQ(v1.format_version, 1);
    EXPECT_TRUE(v1.sections.empty());
    const CheckpointData d = checkpoint_in_sections(v1);
    EXPECT_EQ(d.format_version, checkpoint_format_version);
    std::set<std::string> expected{"particles", "engine", "observers", "totals", "controller", "glued"};
    if (scene == "couette") expected.insert("profiles");
    EXPECT_EQ(section_names(d), expected);
    for (const auto& [name, version] : d.sections) EXPECT_EQ(version, 1) << name;
    // Every array is a declared field: nothing of format 1 is left under its old name.
    EXPECT_EQ(stored_keys(d), declared_keys(expected));
    EXPECT_NO_THROW((void)load_engine_state(d));
  }
}

// The converter moves values, never recomputes them: each positional element lands in its field.
TEST(Format1, EachPositionalValueLandsInItsNamedField) {
  const CheckpointData v1 = fixture_checkpoint("couette");
  const CheckpointData d = checkpoint_in_sections(v1);
  const auto& counts = v1.u64.at("totals.counts");
  const auto& scalars = v1.f64.at("totals.scalars");
  const auto& state = v1.f64.at("controller.state");
  const auto& kinetic = v1.f64.at("engine.kinetic");
  const auto& glued = v1.f64.at("glued");
  ASSERT_EQ(counts.size(), 9u);
  ASSERT_EQ(scalars.size(), 7u);
  ASSERT_EQ(glued.size(), 20u);  // top.glued = 5
  EXPECT_GT(counts[0], 0u);
  const std::vector<std::pair<const char*, std::vector<std::uint64_t>>> u{
      {"totals.events", {counts[0]}},
      {"totals.pair_collisions", {counts[1]}},
      {"totals.wall_collisions", {counts[2], counts[3], counts[4], counts[5]}},
      {"totals.glued_collisions", {counts[6]}},
      {"totals.cell_crossings", {counts[7]}},
      {"totals.stale_events", {counts[8]}}};
  for (const auto& [k, v] : u) EXPECT_EQ(d.u64.at(k), v) << k;
  const char* names[] = {"work_glued", "dissipated_glued", "dissipated_pp", "torque_glued",
                         "virial",     "ke_integral",      "measure_from"};
  for (int k = 0; k < 7; ++k)
    EXPECT_TRUE(same_bits(d.f64.at(std::string("totals.") + names[k]), {scalars[k]})) << names[k];
  const char* controller[] = {"origin", "y", "v", "impulse"};
  for (int k = 0; k < 4; ++k)
    EXPECT_TRUE(same_bits(d.f64.at(std::string("controller.") + controller[k]), {state[k]})) << controller[k];
  const char* engine[] = {"kinetic_integral", "kinetic_level", "kinetic_since"};
  for (int k = 0; k < 3; ++k)
    EXPECT_TRUE(same_bits(d.f64.at(std::string("engine.") + engine[k]), {kinetic[k]})) << engine[k];
  for (int g = 0; g < 5; ++g) {
    EXPECT_TRUE(same_bits(std::vector<double>(d.f64.at("glued.c0").begin() + 3 * g,
                                              d.f64.at("glued.c0").begin() + 3 * g + 3),
                          std::vector<double>(glued.begin() + 4 * g, glued.begin() + 4 * g + 3)));
    EXPECT_TRUE(same_bits(std::vector<double>{d.f64.at("glued.radius")[g]}, {glued[4 * g + 3]}));
  }
  EXPECT_EQ(d.i64.at("observers.next_sample"), v1.i64.at("engine.next_sample"));
  EXPECT_EQ(d.i64.at("controller.steps"), v1.i64.at("controller.steps"));
  for (const char* same : {"particles.r", "particles.v", "particles.w", "particles.t", "totals.work", "engine.time"})
    EXPECT_TRUE(same_bits(d.f64.at(same), v1.f64.at(same))) << same;
  EXPECT_EQ(d.u64.at("engine.rng_state"), v1.u64.at("engine.rng_state"));
  for (const char* f : {"y.nu", "y.vscaled", "r.inside", "r.count"})
    EXPECT_TRUE(same_bits(d.f64.at(std::string("profiles.") + f), v1.f64.at(std::string("profile.") + f))) << f;
  EXPECT_EQ(d.i64.at("profiles.samples"), v1.i64.at("profile.samples"));
  EXPECT_EQ(d.i64.at("profiles.window_index"), v1.i64.at("profile.window_index"));
}

// Early 0.1.0 checkpoints lack engine.kinetic and the profiles' per-bin sample counts: the
// converter fills them as 0.1.0's loader did (the level NaN, recomputed by the engine; every
// sample counted in every bin).
TEST(Format1, FieldsOfEarly010BuildsAreFilledAsTheirLoaderDid) {
  CheckpointData v1 = fixture_checkpoint("couette");
  v1.f64.erase("engine.kinetic");
  v1.f64.erase("profile.y.inside");
  v1.f64.erase("profile.r.inside");
  const fs::path file = test_dir() / "early.h5";
  write_checkpoint_file(file, v1);  // format 1, as read
  const CheckpointData d = checkpoint_in_sections(read_checkpoint_file(file));
  EXPECT_TRUE(same_bits(d.f64.at("engine.kinetic_integral"), {v1.f64.at("totals.scalars")[5]}));
  EXPECT_TRUE(std::isnan(d.f64.at("engine.kinetic_level").at(0)));
  EXPECT_TRUE(same_bits(d.f64.at("engine.kinetic_since"), v1.f64.at("engine.time")));
  const double samples = static_cast<double>(v1.i64.at("profile.samples").at(0));
  EXPECT_EQ(d.f64.at("profiles.y.inside"), std::vector<double>(10, samples));
  EXPECT_EQ(d.f64.at("profiles.r.inside"), std::vector<double>(4, samples));
  EXPECT_NO_THROW((void)load_engine_state(d));
}

TEST(Format1, AFieldMissingOrOfTheWrongSizeIsNamed) {
  CheckpointData v1 = fixture_checkpoint("periodic");
  v1.u64.at("totals.counts").pop_back();
  EXPECT_EQ(file_error([&] { (void)checkpoint_in_sections(v1); }),
            "checkpoint (format 1): field 'totals.counts' has 8 values, expected 9");
  v1 = fixture_checkpoint("periodic");
  v1.f64.erase("controller.state");
  EXPECT_EQ(file_error([&] { (void)checkpoint_in_sections(v1); }),
            "checkpoint (format 1): missing field 'controller.state'");
  v1 = fixture_checkpoint("periodic");
  v1.f64.at("glued").push_back(1.0);
  EXPECT_EQ(file_error([&] { (void)checkpoint_in_sections(v1); }),
            "checkpoint (format 1): field 'glued' has 1 values, not a list of (x, y, z, radius)");
}

// The converted checkpoint is the one this build writes of the same state, array for array and
// bit for bit; written, it reads back as it was.
TEST(Format1, ConvertedCheckpointIsWhatThisBuildWritesOfTheSameState) {
  for (const std::string scene : scenes) {
    SCOPED_TRACE(scene);
    const CheckpointData converted = checkpoint_in_sections(fixture_checkpoint(scene));
    const fs::path dir = test_dir();
    expect_same_checkpoint(written_by_this_build(converted, dir), converted, scene + " at t = 0.1 s");
    write_checkpoint_file(dir / "converted.h5", converted);
    expect_same_checkpoint(read_checkpoint_file(dir / "converted.h5"), converted, scene + " written and read");
  }
}

// `shearcell resume` of 0.1.0's run directories: the run file 0.1.0's resume wrote, dataset for
// dataset and attribute for attribute, and a final checkpoint that is 0.1.0's converted.
TEST(Format1, ResumingA010RunGivesWhat010sResumeGave) {
  for (const std::string scene : scenes) {
    SCOPED_TRACE(scene);
    const fs::path scratch = test_dir();
    const fs::path dir = fixture_run(scene, scratch);
    const auto r = run_command("cd '" + scratch.string() + "' && SHEARCELL_NO_FSYNC=1 " +
                               shearcell::testing::shearcell_bin() + " resume " + scene);
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_EQ(r.output, "") << "a resume of a format-1 checkpoint says nothing";
    gunzip(fixtures / scene / "resumed-run.h5.gz", scratch / "expected-run.h5");
    gunzip(fixtures / scene / "resumed-ckpt-000004.h5.gz", scratch / "expected-ckpt.h5");
    expect_same_file(dir / "run.h5", scratch / "expected-run.h5");
    const CheckpointData ours = read_checkpoint_file(dir / "checkpoints" / "ckpt-000004.h5");
    const CheckpointData theirs = read_checkpoint_file(scratch / "expected-ckpt.h5");
    EXPECT_EQ(theirs.format_version, 1);
    EXPECT_EQ(ours.format_version, checkpoint_format_version);
    EXPECT_EQ(ours.t, 0.3);
    expect_same_checkpoint(ours, checkpoint_in_sections(theirs), scene + " at t = 0.3 s");
  }
}

// ----------------------------------------------------------------------------- refusals

namespace {

// The couette fixture in this build's format: every section, profiles included.
const CheckpointData& current() {
  static const CheckpointData d = checkpoint_in_sections(fixture_checkpoint("couette"));
  return d;
}

// What a resume reads of `d`: the engine's sections, then the profiles'.
void read_state(const CheckpointData& d, const fs::path& scratch) { (void)written_by_this_build(d, scratch); }

template <class T> std::vector<T>* array(CheckpointData& d, const std::string& key) {
  auto& m = arrays_of<T>(d);
  const auto it = m.find(key);
  return it == m.end() ? nullptr : &it->second;
}

}  // namespace

TEST(Sections, AnotherVersionOrNoneIsRefusedNamingTheSection) {
  const fs::path scratch = test_dir();
  ASSERT_NO_THROW(read_state(current(), scratch));
  for (const SectionDeclaration* s : all_sections()) {
    for (const std::int64_t v : {s->version() + 1, s->version() - 1, std::int64_t{-7}}) {
      CheckpointData d = current();
      d.sections.at(s->name()) = v;
      const std::string expected = "checkpoint: section '" + s->name() + "' version " + std::to_string(v) +
                                   (v > s->version() ? " is newer than this program reads ("
                                                     : " is not one this program reads (") +
                                   std::to_string(s->version()) + ")";
      EXPECT_EQ(file_error([&] { read_state(d, scratch); }), expected);
    }
    CheckpointData d = current();
    d.sections.erase(s->name());
    EXPECT_EQ(file_error([&] { read_state(d, scratch); }), "checkpoint: missing section '" + s->name() + "'");
  }
}

// Walking the declarations: every field of a fixed size, one value more or one fewer; every field
// of the wrong type; every checked floating-point field given a value that check refuses.
TEST(Sections, AFieldOfTheWrongSizeTypeOrValueIsRefusedNamingIt) {
  const fs::path scratch = test_dir();
  int sizes = 0, values = 0;
  for (const SectionDeclaration* s : all_sections()) {
    for (const FieldInfo& f : s->fields()) {
      const std::string key = s->key(f.name);
      SCOPED_TRACE(key);
      const auto resize = [&](CheckpointData& d, int by) {
        const auto change = [by](auto* v) {
          if (by > 0) v->push_back({});
          else v->pop_back();
        };
        if (f.type == FieldType::f64) change(array<double>(d, key));
        else if (f.type == FieldType::i64) change(array<std::int64_t>(d, key));
        else change(array<std::uint64_t>(d, key));
      };
      const bool sized = f.size != FieldInfo::any_size || s->name() == "profiles";  // the profiles': the bins
      if (sized) {
        for (const int by : {+1, -1}) {
          CheckpointData d = current();
          resize(d, by);
          const std::string m = file_error([&] { read_state(d, scratch); });
          // A table's first column sets its rows: then a later column is found short.
          EXPECT_NE(m.find(s->rows() ? "field '" + s->name() + "." : "field '" + key + "' has "), std::string::npos)
              << m;
          EXPECT_EQ(m.find('\n'), std::string::npos) << m;
          ++sizes;
        }
      }
      CheckpointData d = current();
      if (f.type == FieldType::f64) {
        d.i64[key] = std::vector<std::int64_t>(d.f64.at(key).size());
        d.f64.erase(key);
      } else {
        d.f64[key] = std::vector<double>(f.type == FieldType::i64 ? d.i64.at(key).size() : d.u64.at(key).size());
        d.i64.erase(key);
        d.u64.erase(key);
      }
      EXPECT_EQ(file_error([&] { read_state(d, scratch); }), "checkpoint: missing field '" + key + "'");
      if (f.type != FieldType::f64 || f.check.kind == FieldCheck::none) continue;
      for (const double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                               -std::numeric_limits<double>::infinity(), 0.0}) {
        CheckpointData e = current();
        std::vector<double>& v = e.f64.at(key);
        const bool refused = f.check.kind == FieldCheck::positive ? !(bad > 0.0 && std::isfinite(bad))
                             : f.check.kind == FieldCheck::finite_or_nan ? std::isinf(bad)
                                                                         : !std::isfinite(bad);
        if (!refused || v.empty()) continue;
        v.back() = bad;
        const std::string m = file_error([&] { read_state(e, scratch); });
        EXPECT_EQ(m.rfind("checkpoint: field '" + key + "' value " + std::to_string(v.size() - 1) + " is not ", 0), 0u)
            << m;
        ++values;
      }
    }
  }
  EXPECT_GT(sizes, 60);
  EXPECT_GT(values, 60);
}

// At the command line: one line naming the checkpoint file and the section, exit status 4.
TEST(Sections, ResumeRefusesASectionOfAnotherVersionInOneLine) {
  const fs::path scratch = test_dir();
  const fs::path dir = fixture_run("couette", scratch);
  CheckpointData d = current();
  d.sections.at("totals") = 2;
  write_checkpoint_file(dir / "checkpoints" / "ckpt-000002.h5", d);
  const std::string run_file = slurp(dir / "run.h5");
  const auto r = run_command("cd '" + scratch.string() + "' && SHEARCELL_NO_FSYNC=1 " +
                             shearcell::testing::shearcell_bin() + " resume couette");
  EXPECT_EQ(r.status, 4);
  EXPECT_EQ(r.output,
            "shearcell: couette/checkpoints/ckpt-000002.h5: section 'totals' version 2 is newer than this program "
            "reads (1)\n");
  EXPECT_TRUE(slurp(dir / "run.h5") == run_file) << "the refused resume changed run.h5";
  EXPECT_FALSE(fs::exists(dir / "checkpoints" / "ckpt-000003.h5"));
}

// Written by this build: format 2, every declared section, and no array outside them.
TEST(Sections, ThisBuildWritesEveryArrayInADeclaredSection) {
  const fs::path scratch = test_dir();
  const fs::path dir = fixture_run("periodic", scratch);
  const auto r = run_command("cd '" + scratch.string() + "' && SHEARCELL_NO_FSYNC=1 " +
                             shearcell::testing::shearcell_bin() + " resume periodic --until 0.15");
  ASSERT_EQ(r.status, 0) << r.output;
  const CheckpointData d = read_checkpoint_file(dir / "checkpoints" / "ckpt-000003.h5");
  EXPECT_EQ(d.format_version, 2);
  const std::set<std::string> expected{"particles", "engine", "observers", "totals", "controller", "glued"};
  EXPECT_EQ(section_names(d), expected);
  EXPECT_EQ(stored_keys(d), declared_keys(expected));
  EXPECT_TRUE(d.strings.empty());
}

// ----------------------------------------------------------------------------- docs

namespace {

std::string cell(std::string s) {
  std::string out;
  for (const char c : s) out += c == '<' ? std::string("\\<") : c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

std::string values_of(const SectionDeclaration& s, const FieldInfo& f) {
  std::string v = field_type_name(f.type);
  if (f.size == FieldInfo::any_size) v += "[n]";
  else if (f.size != 1) v.append("[").append(std::to_string(f.size)).append("]");
  if (s.rows()) v += " per row";
  return v;
}

// Two fields of one row: the same declaration but for one part of their names (profiles.y.nu and
// profiles.r.nu), shown as profiles.{y,r}.nu. Empty when they are not.
std::string merged_key(const SectionDeclaration& s, const FieldInfo& a, const FieldInfo& b) {
  if (a.type != b.type || a.size != b.size || a.check.kind != b.check.kind || a.meaning != b.meaning) return {};
  const std::size_t da = a.name.find('.'), db = b.name.find('.');
  if (da == std::string::npos || db == std::string::npos || a.name.substr(da) != b.name.substr(db)) return {};
  return s.key("{" + a.name.substr(0, da) + "," + b.name.substr(0, db) + "}" + a.name.substr(da));
}

}  // namespace

// docs/checkpoints.md carries the table of sections between two markers, made from the
// declarations. To regenerate it: SHEARCELL_UPDATE_DOCS=1 test_checkpoint_sections --gtest_filter=SectionsDocs.*
TEST(SectionsDocs, TableIsTheDeclarations) {
  std::ostringstream t;
  t << "\n| field | type | accepts | unit, meaning |\n|---|---|---|---|\n";
  for (const SectionDeclaration* s : all_sections()) {
    t << "| **`" << s->name() << "`** version " << s->version() << " | | | " << cell(s->meaning()) << " |\n";
    const std::vector<FieldInfo>& fields = s->fields();
    for (std::size_t k = 0; k < fields.size(); ++k) {
      const FieldInfo& f = fields[k];
      std::string key = k + 1 < fields.size() ? merged_key(*s, f, fields[k + 1]) : "";
      if (key.empty()) key = s->key(f.name);
      else ++k;
      t << "| `" << key << "` | " << values_of(*s, f) << " | " << cell(describe(f.check)) << " | " << cell(f.meaning)
        << " |\n";
    }
  }
  const std::string table = t.str();
  const fs::path doc = fs::path(SHEARCELL_SOURCE_DIR) / "docs" / "checkpoints.md";
  const std::string text = slurp(doc);
  const std::string begin = "<!-- sections:begin -->", end = "<!-- sections:end -->";
  const std::size_t b = text.find(begin), e = text.find(end);
  ASSERT_TRUE(b != std::string::npos && e != std::string::npos && b < e) << "markers missing in " << doc;
  const std::string documented = text.substr(b + begin.size(), e - b - begin.size());
  if (std::getenv("SHEARCELL_UPDATE_DOCS") && documented != table) {
    std::ofstream(doc) << text.substr(0, b + begin.size()) << table << text.substr(e);
    GTEST_SKIP() << "rewrote the sections table in " << doc;
  }
  EXPECT_EQ(documented, table)
      << "regenerate: SHEARCELL_UPDATE_DOCS=1 test_checkpoint_sections --gtest_filter=SectionsDocs.*";
}
