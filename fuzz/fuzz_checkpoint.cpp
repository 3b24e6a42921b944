// libFuzzer target: the checkpoint reader and what resume does with its result
// (read_checkpoint_file, load_engine_state, the stored configuration, and a Simulation built
// from both, as resume_run does).
//
// Two kinds of input:
//  - raw: the input bytes are the checkpoint file (seeds: real checkpoints made by
//    scripts/fuzz.sh);
//  - "SCED" + bytes: edits to a small valid checkpoint built once at start-up. First at the
//    payload level (fields deleted, resized, moved to another type, given hostile values; a
//    section's version changed or the section removed; the configuration text replaced),
//    written with a correct checksum so the reader's checks after the checksum are reached;
//    then optionally HDF5-level edits (fuzz/h5_edit.hpp).
// Checked: every step either succeeds or throws FileError (or InputError / SimulationError for
// the configuration and the engine); nothing else escapes, nothing crashes.
#include <fuzzer/FuzzedDataProvider.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "checkpoints/checkpoint_file.hpp"
#include "engine/app/state_io.hpp"
#include "core/error.hpp"
#include "engine/scene/config.hpp"
#include "engine/simulation/simulation.hpp"
#include "fuzz/fuzz_support.hpp"
#include "fuzz/h5_edit.hpp"

namespace {

using namespace shearcell;

struct Base {
  CheckpointData data;
  std::vector<fuzz::H5Object> objects;
};

// A real engine state: 8 particles on a ring in a 4 <d> high cell under a top wall with 2 glued
// particles, built by hand (the packer is too slow under the sanitizers) and run for 100 events.
const Base& base() {
  static const Base b = [] {
    Base out;
    const Config config = parse_config_text(
        "", {"particles.n=8", "cell.height=4", "top.glued=2", "particles.d_min=1", "particles.d_max=1", "run.seed=7"});
    EngineState s;
    for (int i = 0; i < 8; ++i) {
      const double a = 2 * M_PI * i / 8;
      s.particles.push_back(Particle::sphere(1.0, Vec3(10 * std::cos(a), 2, 10 * std::sin(a)),
                                             Vec3(3 * std::sin(a), 1 - 0.25 * i, -2 * std::cos(a))));
    }
    s.glued = {GluedParticle{Vec3(10, 4, 0), 0.5}, GluedParticle{Vec3(-10, 4, 0), 0.5}};
    s.rng_state = {1, 2, 3, 4};
    Simulation sim(config, s);
    sim.run_events(100);
    out.data.t = sim.time();
    out.data.config = to_ini(config);
    out.data.run_lengths = {10, 2, 0, 1, 0};
    store_engine_state(sim.state(), out.data);
    out.data.strings["observer.note"] = "fuzz base";
    const auto path = fuzz::scratch_dir() / "base-ckpt.h5";
    write_checkpoint_file(path, out.data);
    out.objects = fuzz::list_objects(path);
    return out;
  }();
  return b;
}

std::vector<std::string> field_names(const CheckpointData& d) {
  std::vector<std::string> names;
  for (const auto& [n, v] : d.f64) names.push_back("f64:" + n);
  for (const auto& [n, v] : d.i64) names.push_back("i64:" + n);
  for (const auto& [n, v] : d.u64) names.push_back("u64:" + n);
  return names;
}

template <class T> T hostile(FuzzedDataProvider& in) {
  if constexpr (std::is_floating_point_v<T>) {
    static constexpr std::array<double, 8> values{std::numeric_limits<double>::quiet_NaN(),
                                                  std::numeric_limits<double>::infinity(),
                                                  -std::numeric_limits<double>::infinity(),
                                                  0.0, -1.0, 1e300, -1e-300, 0.5};
    return in.ConsumeBool() ? in.PickValueInArray(values) : in.ConsumeFloatingPoint<double>();
  } else {
    static constexpr std::array<T, 6> values{T(-1), T(0), T(1), std::numeric_limits<T>::max(),
                                             std::numeric_limits<T>::min(), T(std::int64_t{1} << 31)};
    return in.ConsumeBool() ? in.PickValueInArray(values) : in.ConsumeIntegral<T>();
  }
}

template <class T> void edit_vector(std::vector<T>& v, std::size_t n_particles, FuzzedDataProvider& in) {
  switch (in.ConsumeIntegralInRange(0, 2)) {
    case 0: {
      const std::array<std::size_t, 10> sizes{0, 1, 3, 4, 7, 9, n_particles - 1, n_particles + 1,
                                              3 * n_particles - 1, 3 * n_particles + 1};
      v.resize(in.PickValueInArray(sizes), T{});
      break;
    }
    default:
      if (!v.empty()) {
        const int k = in.ConsumeIntegralInRange(1, 4);
        for (int j = 0; j < k; ++j) v[in.ConsumeIntegralInRange<std::size_t>(0, v.size() - 1)] = hostile<T>(in);
      }
      break;
  }
}

void edit_payload(CheckpointData& d, std::size_t n, FuzzedDataProvider& in) {
  const int edits = in.ConsumeIntegralInRange(0, 6);
  for (int e = 0; e < edits && in.remaining_bytes() > 0; ++e) {
    const std::vector<std::string> names = field_names(d);
    const int op = in.ConsumeIntegralInRange(0, 6);
    if (op == 6) {  // a section of another version, or none
      if (d.sections.empty()) continue;
      auto it = std::next(d.sections.begin(), in.ConsumeIntegralInRange<std::ptrdiff_t>(
                                                  0, static_cast<std::ptrdiff_t>(d.sections.size()) - 1));
      if (in.ConsumeBool()) d.sections.erase(it);
      else it->second = hostile<std::int64_t>(in);
      continue;
    }
    if (op == 4) {
      d.config = in.ConsumeBool() ? in.ConsumeRandomLengthString(512) : d.config + "\n" + in.ConsumeRandomLengthString(64);
      continue;
    }
    if (op == 5) {
      d.t = hostile<double>(in);
      continue;
    }
    if (names.empty()) continue;
    const std::string pick = names[in.ConsumeIntegralInRange<std::size_t>(0, names.size() - 1)];
    const std::string kind = pick.substr(0, 3), name = pick.substr(4);
    auto apply = [&](auto& map) {
      auto& v = map[name];
      if (op == 0) {
        map.erase(name);
      } else if (op == 1 || op == 2) {
        edit_vector(v, n, in);
      } else {  // the same name under another element type
        const std::size_t size = v.size();
        map.erase(name);
        switch (in.ConsumeIntegralInRange(0, 2)) {
          case 0: d.f64[name].assign(size, 1.0); break;
          case 1: d.i64[name].assign(size, 1); break;
          default: d.u64[name].assign(size, 1); break;
        }
      }
    };
    if (kind == "f64") apply(d.f64);
    else if (kind == "i64") apply(d.i64);
    else apply(d.u64);
  }
}

bool clean(const std::exception& e) {
  return dynamic_cast<const FileError*>(&e) || dynamic_cast<const InputError*>(&e) ||
         dynamic_cast<const SimulationError*>(&e);
}

void exercise(const std::filesystem::path& path) {
  try {
    const CheckpointData d = read_checkpoint_file(path);
    EngineState state = load_engine_state(d);
    const Config config = parse_config_text(d.config, {});
    Simulation sim(config, std::move(state));
    sim.run_events(20);
  } catch (const std::exception& e) {
    if (!clean(e)) fuzz::unexpected("fuzz_checkpoint", &e);
  } catch (...) {
    fuzz::unexpected("fuzz_checkpoint", nullptr);
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  (void)base();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = fuzz::scratch_dir() / "input-ckpt.h5";
  if (size >= 4 && std::memcmp(data, "SCED", 4) == 0) {
    FuzzedDataProvider in(data + 4, size - 4);
    const Base& b = base();
    CheckpointData d = b.data;
    const bool h5_edits = in.ConsumeIntegralInRange(0, 3) == 0;
    edit_payload(d, d.f64.at("particles.t").size(), in);
    write_checkpoint_file(path, d);
    if (h5_edits) fuzz::apply_edits(path, b.objects, in);
    exercise(path);
  } else {
    fuzz::write_bytes(path, data, size);
    exercise(path);
  }
  return 0;
}
