#include "checkpoints/checkpoint_file.hpp"

#include <algorithm>
#include <bit>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cinttypes>
#include <cstdio>
#include <limits>
#include <span>
#include <stdexcept>
#include <system_error>
#include <thread>
#include <utility>

#include "checkpoints/h5.hpp"
#include "core/error.hpp"
#include "core/fnv.hpp"

#ifndef SHEARCELL_VERSION
#define SHEARCELL_VERSION "unknown"
#endif

namespace shearcell {

namespace fs = std::filesystem;

namespace {

static_assert(std::endian::native == std::endian::little, "the checksum hashes values as little-endian bytes");

constexpr const char* kKind = "shearcell checkpoint";

struct Fnv1a {
  std::uint64_t h = fnv1a_seed;
  void bytes(const void* p, std::size_t n) { h = fnv1a(h, p, n); }
  void u64(std::uint64_t v) { bytes(&v, sizeof v); }
  void str(const std::string& s) {
    u64(s.size());
    bytes(s.data(), s.size());
  }
  template <class T> void array(const std::map<std::string, std::vector<T>>& m) {
    u64(m.size());
    for (const auto& [name, v] : m) {
      str(name);
      u64(v.size());
      bytes(v.data(), v.size() * sizeof(T));
    }
  }
};

void check_name(const std::string& name, const char* section) {
  if (name.empty() || name.find('/') != std::string::npos || name == "." || name == "..")
    throw std::invalid_argument(std::string("checkpoint ") + section + " name '" + name +
                                "': must be non-empty and contain no '/'");
}

std::string hex(std::uint64_t v) {
  char buf[19];
  std::snprintf(buf, sizeof buf, "0x%016" PRIx64, v);
  return buf;
}

template <class T>
void read_arrays(const h5::File& f, const char* group, std::uintmax_t file_size,
                  std::map<std::string, std::vector<T>>& out) {
  const h5::Group g = f.group(group);
  for (const std::string& name : g.children()) {
    const h5::Dataset ds = g.open_dataset(name);
    // Guards against a corrupted shape asking for more memory than the file could ever hold
    // (checkpoint arrays are stored uncompressed; the products must not overflow either).
    std::uintmax_t bytes = 0;
    if (__builtin_mul_overflow(ds.rows(), ds.row_size(), &bytes) || __builtin_mul_overflow(bytes, sizeof(T), &bytes) ||
        bytes > file_size)
      throw FileError(ds.where() + ": claims " + std::to_string(ds.rows()) + " x " + std::to_string(ds.row_size()) +
                      " values, more than the file holds (file truncated or corrupted?)");
    out[name] = ds.read<T>();
  }
}

constexpr std::pair<const char*, std::uint64_t RunLengths::*> kLengthFields[] = {
    {"walls", &RunLengths::walls},
    {"series", &RunLengths::series},
    {"controller", &RunLengths::controller},
    {"profiles", &RunLengths::profiles},
    {"snapshots", &RunLengths::snapshots},
};

// Test hook for the kill trials (scripts/kill-trials.sh, tests/test_faults.cpp): with the variable
// set to N > 0, sleep N ms. Unset (always, outside those tests) it does nothing; it never changes
// what is written.
void test_pause(const char* variable) {
  static const long ms = [variable] {
    const char* v = std::getenv(variable);
    return v != nullptr ? std::strtol(v, nullptr, 10) : 0L;
  }();
  if (ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(ms));
}

}  // namespace

std::uint64_t checkpoint_checksum(const CheckpointData& d) {
  Fnv1a h;
  h.bytes(&d.t, sizeof d.t);
  h.str(d.config);
  for (const auto& [name, member] : kLengthFields) h.u64(d.run_lengths.*member);
  h.array(d.f64);
  h.array(d.i64);
  h.array(d.u64);
  h.u64(d.strings.size());
  for (const auto& [name, s] : d.strings) {
    h.str(name);
    h.str(s);
  }
  if (d.format_version >= 2) {
    h.u64(d.sections.size());
    for (const auto& [name, version] : d.sections) {
      h.str(name);
      h.u64(static_cast<std::uint64_t>(version));
    }
  }
  return h.h;
}

void write_checkpoint_file(const fs::path& path, const CheckpointData& d) {
  if (d.format_version != 1 && d.format_version != checkpoint_format_version)
    throw std::invalid_argument("checkpoint format_version " + std::to_string(d.format_version) +
                                ": this program writes 1 or " + std::to_string(checkpoint_format_version));
  if (d.format_version == 1 && !d.sections.empty())
    throw std::invalid_argument("checkpoint format 1 has no sections");
  for (const auto& [n, v] : d.sections) check_name(n, "section");
  for (const auto& [n, v] : d.f64) check_name(n, "f64");
  for (const auto& [n, v] : d.i64) check_name(n, "i64");
  for (const auto& [n, v] : d.u64) check_name(n, "u64");
  for (const auto& [n, v] : d.strings) check_name(n, "string");
  h5::File f = h5::File::create(path);
  {
    h5::Group& root = f.root();
    root.set_attr("format_version", d.format_version);
    root.set_attr("kind", kKind);
    root.set_attr("program_version", SHEARCELL_VERSION);
    root.set_attr("t", d.t);
    root.set_attr("config", d.config);
    root.set_attr("checksum_algorithm", "fnv1a-64");
    root.set_attr("checksum", checkpoint_checksum(d));
    h5::Group lengths = root.create_group("run_lengths");
    for (const auto& [name, member] : kLengthFields) lengths.set_attr(name, d.run_lengths.*member);
    if (d.format_version >= 2) {
      h5::Group sections = root.create_group("sections");
      for (const auto& [n, v] : d.sections) sections.set_attr(n, v);
    }
    h5::Group f64 = root.create_group("f64");
    for (const auto& [n, v] : d.f64) f64.write_dataset<double>(n, v, {}, false);  // the FNV checksum covers them
    test_pause("SHEARCELL_TEST_CHECKPOINT_PAUSE_MS");  // half written: the kill tests' window
    h5::Group i64 = root.create_group("i64");
    for (const auto& [n, v] : d.i64) i64.write_dataset<std::int64_t>(n, v, {}, false);
    h5::Group u64 = root.create_group("u64");
    for (const auto& [n, v] : d.u64) u64.write_dataset<std::uint64_t>(n, v, {}, false);
    h5::Group strings = root.create_group("strings");
    for (const auto& [n, v] : d.strings) strings.set_attr(n, v);
  }
  f.close();
}

CheckpointData read_checkpoint_file(const fs::path& path) {
  const h5::File f = h5::File::open_read(path);
  const h5::Group& root = f.root();
  if (!root.has_attr("format_version") || !root.has_attr("kind") || root.attr_string("kind") != kKind)
    throw FileError(f.name() + ": not a shearcell checkpoint");
  const int v = root.attr_int("format_version");
  if (v > checkpoint_format_version)
    throw FileError(f.name() + ": checkpoint format version " + std::to_string(v) +
                    " is newer than this program supports (" + std::to_string(checkpoint_format_version) + ")");
  if (v < 1)
    throw FileError(f.name() + ": checkpoint format version " + std::to_string(v) +
                    " is not one this program reads (1 to " + std::to_string(checkpoint_format_version) + ")");
  std::error_code ec;
  std::uintmax_t size = fs::file_size(path, ec);
  if (ec) size = std::numeric_limits<std::uintmax_t>::max();
  CheckpointData d;
  d.format_version = v;
  d.t = root.attr_double("t");
  d.config = root.attr_string("config");
  const h5::Group lengths = f.group("run_lengths");
  for (const auto& [name, member] : kLengthFields) d.run_lengths.*member = lengths.attr_uint64(name);
  if (v >= 2) {
    const h5::Group sections = f.group("sections");
    for (const std::string& name : sections.attr_names()) d.sections[name] = sections.attr_int64(name);
  }
  read_arrays(f, "f64", size, d.f64);
  read_arrays(f, "i64", size, d.i64);
  read_arrays(f, "u64", size, d.u64);
  const h5::Group strings = f.group("strings");
  for (const std::string& name : strings.attr_names()) d.strings[name] = strings.attr_string(name);
  const std::uint64_t stored = root.attr_uint64("checksum");
  const std::uint64_t computed = checkpoint_checksum(d);
  if (stored != computed)
    throw FileError(f.name() + ": checksum mismatch (stored " + hex(stored) + ", computed " + hex(computed) +
                    "): file corrupted");
  return d;
}

// --------------------------------------------------------------------------- sections

const char* field_type_name(FieldType type) {
  switch (type) {
    case FieldType::f64: return "f64";
    case FieldType::i64: return "i64";
    case FieldType::u64: return "u64";
  }
  return "?";
}

std::string describe(const FieldCheck& c) {
  switch (c.kind) {
    case FieldCheck::none: return "any";
    case FieldCheck::finite: return "finite";
    case FieldCheck::finite_or_nan: return "finite or NaN";
    case FieldCheck::positive: return "finite, > 0";
    case FieldCheck::range: return "in [" + std::to_string(c.lo) + ", " + std::to_string(c.hi) + "]";
  }
  return "?";
}

void SectionDeclaration::expect_in(const CheckpointData& data) const {
  const auto it = data.sections.find(name_);
  if (it == data.sections.end()) throw FileError("checkpoint: missing section '" + name_ + "'");
  // Each section has one version a program reads: a newer one comes from a newer program (whose
  // fields this one would misread), an older one from a format this program converts first.
  if (it->second > version_)
    throw FileError("checkpoint: section '" + name_ + "' version " + std::to_string(it->second) +
                    " is newer than this program reads (" + std::to_string(version_) + ")");
  if (it->second != version_)
    throw FileError("checkpoint: section '" + name_ + "' version " + std::to_string(it->second) +
                    " is not one this program reads (" + std::to_string(version_) + ")");
}

void SectionDeclaration::wrong_size(const std::string& key, std::size_t got, std::size_t expected) {
  throw std::logic_error("checkpoint field '" + key + "': " + std::to_string(got) + " values written, " +
                         std::to_string(expected) + " declared");
}

namespace {

template <class T> std::size_t stored_size(const CheckpointData& d, const std::string& key) {
  const auto& m = arrays_of<T>(d);
  const auto it = m.find(key);
  if (it == m.end()) throw FileError("checkpoint: missing field '" + key + "'");
  return it->second.size();
}

}  // namespace

std::size_t SectionDeclaration::stored_rows(const CheckpointData& d) const {
  const FieldInfo& first = fields_.front();
  const std::string k = key(first.name);
  const std::size_t n = first.type == FieldType::f64   ? stored_size<double>(d, k)
                        : first.type == FieldType::i64 ? stored_size<std::int64_t>(d, k)
                                                       : stored_size<std::uint64_t>(d, k);
  if (n % first.size != 0)
    throw FileError("checkpoint: field '" + k + "' has " + std::to_string(n) +
                    " values, not a whole number of rows of " + std::to_string(first.size));
  return n / first.size;
}

template <class T>
const std::vector<T>& checked_field(const CheckpointData& d, const std::string& key, std::size_t size,
                                    const FieldCheck& check) {
  const auto& m = arrays_of<T>(d);
  const auto it = m.find(key);
  if (it == m.end()) throw FileError("checkpoint: missing field '" + key + "'");
  const std::vector<T>& v = it->second;
  if (size != FieldInfo::any_size && v.size() != size)
    throw FileError("checkpoint: field '" + key + "' has " + std::to_string(v.size()) + " values, expected " +
                    std::to_string(size));
  const auto bad = [&](std::size_t i, const std::string& what) {
    throw FileError("checkpoint: field '" + key + "' value " + std::to_string(i) + what);
  };
  switch (check.kind) {
    case FieldCheck::none: break;
    case FieldCheck::finite:
      if constexpr (std::is_floating_point_v<T>)
        for (std::size_t i = 0; i < v.size(); ++i)
          if (!std::isfinite(v[i])) bad(i, " is not finite");
      break;
    case FieldCheck::finite_or_nan:
      if constexpr (std::is_floating_point_v<T>)
        for (std::size_t i = 0; i < v.size(); ++i)
          if (std::isinf(v[i])) bad(i, " is not finite (nor NaN)");
      break;
    case FieldCheck::positive:
      if constexpr (std::is_floating_point_v<T>)
        for (std::size_t i = 0; i < v.size(); ++i)
          if (!(v[i] > 0.0) || !std::isfinite(v[i])) bad(i, " is not a positive number");
      break;
    case FieldCheck::range:
      if constexpr (std::is_integral_v<T>)
        for (std::size_t i = 0; i < v.size(); ++i)
          if (std::cmp_less(v[i], check.lo) || std::cmp_greater(v[i], check.hi))
            bad(i, " = " + std::to_string(v[i]) + " is not " + check.what);
      break;
  }
  return v;
}

template const std::vector<double>& checked_field(const CheckpointData&, const std::string&, std::size_t,
                                                  const FieldCheck&);
template const std::vector<std::int64_t>& checked_field(const CheckpointData&, const std::string&, std::size_t,
                                                        const FieldCheck&);
template const std::vector<std::uint64_t>& checked_field(const CheckpointData&, const std::string&, std::size_t,
                                                         const FieldCheck&);

// --------------------------------------------------------------------------- CheckpointStore

namespace {

constexpr const char* kPrefix = "ckpt-";
constexpr const char* kSuffix = ".h5";
constexpr const char* kTmpSuffix = ".h5.tmp";

// The sequence number in "ckpt-<seq><suffix>", or false if the name is not of that form.
bool parse_seq(const std::string& name, const std::string& suffix, std::uint64_t& seq) {
  const std::string prefix = kPrefix;
  if (name.size() <= prefix.size() + suffix.size() || !name.starts_with(prefix) || !name.ends_with(suffix))
    return false;
  const char* b = name.data() + prefix.size();
  const char* e = name.data() + name.size() - suffix.size();
  if (!std::all_of(b, e, [](char c) { return c >= '0' && c <= '9'; })) return false;
  return std::from_chars(b, e, seq).ec == std::errc{};
}

fs::path entry_path(const fs::path& dir, std::uint64_t seq, const char* suffix) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06" PRIu64, seq);
  return dir / (std::string(kPrefix) + buf + suffix);
}

}  // namespace

CheckpointStore::CheckpointStore(const fs::path& run_dir, int keep) : dir_(run_dir / "checkpoints"), keep_(keep) {
  if (keep < 1) throw std::invalid_argument("checkpoint keep = " + std::to_string(keep) + ": must be >= 1");
}

std::vector<CheckpointEntry> CheckpointStore::list() const {
  std::vector<CheckpointEntry> out;
  std::error_code ec;
  if (!fs::is_directory(dir_, ec)) return out;
  for (const auto& e : fs::directory_iterator(dir_, ec)) {
    std::uint64_t seq;
    if (e.is_regular_file(ec) && parse_seq(e.path().filename().string(), kSuffix, seq)) out.push_back({seq, e.path()});
  }
  if (ec) throw FileError(dir_.string() + ": cannot list checkpoints (" + ec.message() + ")");
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.seq > b.seq; });
  return out;
}

CheckpointEntry CheckpointStore::save(const CheckpointData& data) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw FileError(dir_.string() + ": cannot create directory (" + ec.message() + ")");
  std::vector<CheckpointEntry> existing = list();
  const std::uint64_t seq = existing.empty() ? 1 : existing.front().seq + 1;
  const fs::path tmp = entry_path(dir_, seq, kTmpSuffix);
  const fs::path final_path = entry_path(dir_, seq, kSuffix);
  try {
    write_checkpoint_file(tmp, data);
    h5::sync_path(tmp);
    fs::rename(tmp, final_path, ec);
    if (ec)
      throw FileError(tmp.string() + ": cannot rename to " + final_path.filename().string() + " (" + ec.message() + ")");
  } catch (...) {
    // A failed save (disk full, I/O error) leaves no half-written file; older checkpoints are untouched.
    fs::remove(tmp, ec);
    throw;
  }
  h5::sync_path(dir_);
  test_pause("SHEARCELL_TEST_CHECKPOINT_PAUSE_MS");  // renamed, older ones not yet removed

  // Only now that the new checkpoint is durable may older ones go.
  for (const auto& e : fs::directory_iterator(dir_, ec)) {
    std::uint64_t s;
    if (parse_seq(e.path().filename().string(), kTmpSuffix, s)) fs::remove(e.path(), ec);
  }
  existing.insert(existing.begin(), CheckpointEntry{seq, final_path});
  for (std::size_t i = static_cast<std::size_t>(keep_); i < existing.size(); ++i) fs::remove(existing[i].path, ec);
  return {seq, final_path};
}

LoadedCheckpoint CheckpointStore::load_newest_valid() const {
  const std::vector<CheckpointEntry> entries = list();
  if (entries.empty()) {
    std::error_code ec;
    throw FileError(dir_.string() + ": no checkpoint to resume from (" +
                    (fs::exists(dir_, ec) ? "it holds no ckpt-*.h5" : "the directory is missing") + ")");
  }
  LoadedCheckpoint out;
  for (const CheckpointEntry& e : entries) {
    try {
      out.data = read_checkpoint_file(e.path);
      out.entry = e;
      return out;
    } catch (const FileError& err) {
      out.skipped.push_back({e.path, err.what()});
    }
  }
  // One short line for all of them: each file's name and what was wrong, without its path again.
  std::string reasons;
  for (const auto& s : out.skipped) {
    std::string why = s.reason;
    const std::string prefix = s.path.string() + ": ";
    if (why.rfind(prefix, 0) == 0) why.erase(0, prefix.size());
    if (const auto cut = why.find(" (stored "); cut != std::string::npos) why.erase(cut, why.find(')', cut) + 1 - cut);
    reasons += (reasons.empty() ? "" : "; ") + s.path.filename().string() + ": " + why;
  }
  throw FileError(dir_.string() + ": no valid checkpoint (" + reasons + ")");
}

}  // namespace shearcell
