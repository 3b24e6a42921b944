#pragma once
// Checkpoint files DIR/checkpoints/ckpt-<seq>.h5 (docs/checkpoints.md): a generic payload of named
// arrays and strings, written to a .tmp file, fsynced and renamed atomically; each carries a
// format version and a checksum over its payload, verified on read, so a truncated or corrupted
// checkpoint is detected and an older one used instead. The payload is organised in versioned
// sections of named fields, each declared once (CheckpointSection, CheckpointRows) and written
// and read by walking that declaration.
#include <algorithm>
#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "checkpoints/run_file.hpp"

namespace shearcell {

// 2: the state in versioned sections (CheckpointData::sections). 1 (shearcell 0.1.0): the same
// arrays, positional, without sections; still read, and converted by the engine's state reader
// (engine/app/state_io.hpp, checkpoint_in_sections).
inline constexpr int checkpoint_format_version = 2;

// Everything a checkpoint holds. Names of arrays, strings and sections: non-empty, without '/'.
struct CheckpointData {
  int format_version = checkpoint_format_version;  // as read; write_checkpoint_file writes 1 or 2
  double t = 0;              // simulated time of the checkpoint, s
  std::string config;        // the resolved configuration (INI text)
  RunLengths run_lengths;    // run-file table lengths at the checkpoint
  // Format 2: the version of each section, by name; a section's fields are the arrays named
  // "<section>.<field>". Empty in format 1.
  std::map<std::string, std::int64_t> sections;
  std::map<std::string, std::vector<double>> f64;
  std::map<std::string, std::vector<std::int64_t>> i64;
  std::map<std::string, std::vector<std::uint64_t>> u64;
  std::map<std::string, std::string> strings;
  bool operator==(const CheckpointData&) const = default;
};

// 64-bit FNV-1a over every stored value, in a fixed order (docs/checkpoints.md); the section
// versions are part of it from format 2 on.
std::uint64_t checkpoint_checksum(const CheckpointData& data);

// Writes `data` to `path` as it stands (no temporary file; CheckpointStore::save is the safe way),
// in its format_version (1 only without sections: tests make format-1 files with it).
void write_checkpoint_file(const std::filesystem::path& path, const CheckpointData& data);
// Reads and verifies (format version, checksum); FileError with one line on any problem.
CheckpointData read_checkpoint_file(const std::filesystem::path& path);

// ------------------------------------------------------------------ sections (format 2)

enum class FieldType { f64, i64, u64 };
const char* field_type_name(FieldType type);

// What a reader accepts of a field's values besides their number. A checksum only proves that a
// file is what was written; these keep a state that no run could have produced (NaN, a
// non-positive radius, a cell index out of range) from reaching the engine, whose predictions
// assume finite values.
struct FieldCheck {
  enum Kind { none, finite, finite_or_nan, positive, range };
  Kind kind = none;
  std::int64_t lo = 0, hi = 0;  // range (integer fields): lo <= value <= hi
  const char* what = "";        // range: what such a value is ("a cell index"), for the message
  static constexpr FieldCheck in(std::int64_t lo, std::int64_t hi, const char* what) { return {range, lo, hi, what}; }
};
inline constexpr FieldCheck any_value{};
inline constexpr FieldCheck finite_value{FieldCheck::finite};
inline constexpr FieldCheck finite_or_nan_value{FieldCheck::finite_or_nan};
inline constexpr FieldCheck positive_value{FieldCheck::positive};
std::string describe(const FieldCheck& check);  // "finite", "finite, > 0", "in [-1, 2147483647]", ...

// One declared field: its name within the section, element type, number of values (per row in
// CheckpointRows), what a reader accepts, and its unit and meaning (docs/checkpoints.md).
struct FieldInfo {
  static constexpr std::size_t any_size = std::numeric_limits<std::size_t>::max();
  std::string name;
  FieldType type = FieldType::f64;
  std::size_t size = 1;  // any_size: as many as stored
  FieldCheck check;
  std::string meaning;
};

template <class T> constexpr FieldType field_type_of() {
  if constexpr (std::is_same_v<T, double>) return FieldType::f64;
  else if constexpr (std::is_same_v<T, std::int64_t>) return FieldType::i64;
  else {
    static_assert(std::is_same_v<T, std::uint64_t>, "checkpoint fields are f64, i64 or u64");
    return FieldType::u64;
  }
}
template <class T> std::map<std::string, std::vector<T>>& arrays_of(CheckpointData& d) {
  if constexpr (std::is_same_v<T, double>) return d.f64;
  else if constexpr (std::is_same_v<T, std::int64_t>) return d.i64;
  else return d.u64;
}
template <class T> const std::map<std::string, std::vector<T>>& arrays_of(const CheckpointData& d) {
  return arrays_of<T>(const_cast<CheckpointData&>(d));
}

// The name, version and fields of one section; what CheckpointSection and CheckpointRows share.
class SectionDeclaration {
 public:
  const std::string& name() const { return name_; }
  std::int64_t version() const { return version_; }
  const std::string& meaning() const { return meaning_; }  // what the section holds (docs)
  const std::vector<FieldInfo>& fields() const { return fields_; }
  // A table (CheckpointRows): each field's size is per row, the number of rows is what is stored.
  bool rows() const { return rows_; }
  std::string key(const std::string& field) const { return name_ + "." + field; }  // its array's name
  // FileError unless `data` holds this section in this version: one line naming the section and
  // the version found.
  void expect_in(const CheckpointData& data) const;

 protected:
  SectionDeclaration(std::string name, std::int64_t version, std::string meaning, bool rows)
      : name_(std::move(name)), version_(version), meaning_(std::move(meaning)), rows_(rows) {}
  // Rows of a table: the values of its first field over that field's size per row (FileError if
  // they are not a whole number of rows).
  std::size_t stored_rows(const CheckpointData& data) const;
  // A writer giving a field another number of values than declared: a bug (std::logic_error).
  [[noreturn]] static void wrong_size(const std::string& key, std::size_t got, std::size_t expected);
  std::string name_;
  std::int64_t version_;
  std::string meaning_;
  bool rows_;
  std::vector<FieldInfo> fields_;
};

// The field `key` of `data` as declared: present with `size` values (any_size: any number) that
// pass `check`; FileError naming the field, the value and what was expected.
template <class T>
const std::vector<T>& checked_field(const CheckpointData& data, const std::string& key, std::size_t size,
                                    const FieldCheck& check);

// A section holding one object's fields (time, totals, a controller's state).
template <class Object> class CheckpointSection : public SectionDeclaration {
 public:
  CheckpointSection(std::string name, std::int64_t version, std::string meaning)
      : SectionDeclaration(std::move(name), version, std::move(meaning), false) {}

  // A field of `size` values of type T: get(object) gives them (a container of T), set(object,
  // values) takes the checked values.
  template <class T, class Get, class Set>
  CheckpointSection& field(std::string name, std::size_t size, FieldCheck check, std::string meaning, Get get,
                           Set set) {
    fields_.push_back({std::move(name), field_type_of<T>(), size, check, std::move(meaning)});
    access_.push_back({[get](const Object& o, CheckpointData& d, const std::string& key, std::size_t n) {
                         const auto& values = get(o);
                         std::vector<T>& out = arrays_of<T>(d)[key];
                         out.assign(values.begin(), values.end());
                         if (n != FieldInfo::any_size && out.size() != n) wrong_size(key, out.size(), n);
                       },
                       [set](const CheckpointData& d, const std::string& key, const FieldInfo& f, Object& o) {
                         set(o, checked_field<T>(d, key, f.size, f.check));
                       }});
    return *this;
  }
  // One value, the member `m`.
  template <class T> CheckpointSection& scalar(std::string name, T Object::*m, FieldCheck check, std::string meaning) {
    return field<T>(
        std::move(name), 1, check, std::move(meaning), [m](const Object& o) { return std::array<T, 1>{o.*m}; },
        [m](Object& o, const std::vector<T>& v) { o.*m = v[0]; });
  }
  // K values, the array member `m`, in its order.
  template <class T, std::size_t K>
  CheckpointSection& array(std::string name, std::array<T, K> Object::*m, FieldCheck check, std::string meaning) {
    return field<T>(
        std::move(name), K, check, std::move(meaning), [m](const Object& o) -> const std::array<T, K>& { return o.*m; },
        [m](Object& o, const std::vector<T>& v) { std::copy(v.begin(), v.end(), (o.*m).begin()); });
  }

  // The section's version and every field of `o`, in `data`.
  void write(const Object& o, CheckpointData& data) const {
    data.sections[name_] = version_;
    for (std::size_t k = 0; k < fields_.size(); ++k) access_[k].put(o, data, key(fields_[k].name), fields_[k].size);
  }
  // Every field from `data` into `o` (the fields not declared are left as they are); FileError
  // naming the section or field that is missing, of another version, or of bad values.
  void read(const CheckpointData& data, Object& o) const {
    expect_in(data);
    for (std::size_t k = 0; k < fields_.size(); ++k) access_[k].take(data, key(fields_[k].name), fields_[k], o);
  }

 private:
  struct Access {
    std::function<void(const Object&, CheckpointData&, const std::string&, std::size_t)> put;
    std::function<void(const CheckpointData&, const std::string&, const FieldInfo&, Object&)> take;
  };
  std::vector<Access> access_;
};

// A section holding a table: one row per object (a particle, a glued sphere), each field a column
// of FieldInfo::size values per row. The number of rows is what is stored.
template <class Row> class CheckpointRows : public SectionDeclaration {
 public:
  CheckpointRows(std::string name, std::int64_t version, std::string meaning)
      : SectionDeclaration(std::move(name), version, std::move(meaning), true) {}

  // A column of `Width` values of type T per row: get(row, T* out) writes them, set(row, const
  // T* in) reads the checked ones. They are called in loops over blocks of rows inside one
  // function per column, the columns taken in turn for each block, so a large table is copied
  // at memory speed.
  template <class T, std::size_t Width, class Get, class Set>
  CheckpointRows& column(std::string name, FieldCheck check, std::string meaning, Get get, Set set) {
    fields_.push_back({std::move(name), field_type_of<T>(), Width, check, std::move(meaning)});
    access_.push_back({[](CheckpointData& d, const std::string& key, std::size_t rows) -> void* {
                         std::vector<T>& out = arrays_of<T>(d)[key];
                         out.assign(Width * rows, T{});
                         return out.data();
                       },
                       [get](std::span<const Row> rows, void* out) {
                         T* p = static_cast<T*>(out);
                         for (const Row& r : rows) {
                           get(r, p);
                           p += Width;
                         }
                       },
                       [](const CheckpointData& d, const std::string& key, const FieldInfo& f, std::size_t rows) {
                         return static_cast<const void*>(checked_field<T>(d, key, Width * rows, f.check).data());
                       },
                       [set](std::span<Row> rows, const void* in) {
                         const T* p = static_cast<const T*>(in);
                         for (Row& r : rows) {
                           set(r, p);
                           p += Width;
                         }
                       },
                       Width * sizeof(T)});
    return *this;
  }
  // One value per row, the member `m` (stored as T: an int32 member as i64).
  template <class T, class M>
  CheckpointRows& member(std::string name, M Row::*m, FieldCheck check, std::string meaning) {
    return column<T, 1>(
        std::move(name), check, std::move(meaning), [m](const Row& r, T* out) { *out = static_cast<T>(r.*m); },
        [m](Row& r, const T* in) { r.*m = static_cast<M>(*in); });
  }

  void write(std::span<const Row> rows, CheckpointData& data) const {
    data.sections[name_] = version_;
    std::vector<void*> out;
    for (std::size_t k = 0; k < fields_.size(); ++k)
      out.push_back(access_[k].allocate(data, key(fields_[k].name), rows.size()));
    for (std::size_t from = 0; from < rows.size(); from += kBlock) {
      const std::span<const Row> block = rows.subspan(from, std::min(kBlock, rows.size() - from));
      for (std::size_t k = 0; k < fields_.size(); ++k)
        access_[k].put(block, static_cast<char*>(out[k]) + from * access_[k].row_bytes);
    }
  }
  // The rows in `data`: as many as its first column holds; FileError as CheckpointSection::read,
  // and for columns of different lengths.
  std::vector<Row> read(const CheckpointData& data) const {
    expect_in(data);
    std::vector<Row> rows(stored_rows(data));
    std::vector<const void*> in;
    for (std::size_t k = 0; k < fields_.size(); ++k)
      in.push_back(access_[k].checked(data, key(fields_[k].name), fields_[k], rows.size()));
    for (std::size_t from = 0; from < rows.size(); from += kBlock) {
      const std::span<Row> block = std::span<Row>(rows).subspan(from, std::min(kBlock, rows.size() - from));
      for (std::size_t k = 0; k < fields_.size(); ++k)
        access_[k].take(block, static_cast<const char*>(in[k]) + from * access_[k].row_bytes);
    }
    return rows;
  }

 private:
  static constexpr std::size_t kBlock = 256;  // rows per block: a block of particles stays in L1/L2
  struct Access {
    std::function<void*(CheckpointData&, const std::string&, std::size_t)> allocate;
    std::function<void(std::span<const Row>, void*)> put;
    std::function<const void*(const CheckpointData&, const std::string&, const FieldInfo&, std::size_t)> checked;
    std::function<void(std::span<Row>, const void*)> take;
    std::size_t row_bytes;
  };
  std::vector<Access> access_;
};

struct CheckpointEntry {
  std::uint64_t seq = 0;
  std::filesystem::path path;
};

struct SkippedCheckpoint {
  std::filesystem::path path;
  std::string reason;  // the FileError message
};

struct LoadedCheckpoint {
  CheckpointEntry entry;
  CheckpointData data;
  std::vector<SkippedCheckpoint> skipped;  // newer checkpoints that could not be used, newest first
};

// The checkpoints of one run directory.
class CheckpointStore {
 public:
  // Checkpoints live in run_dir/checkpoints; `keep` = how many of the newest save() leaves (>= 1).
  explicit CheckpointStore(const std::filesystem::path& run_dir, int keep = 3);

  const std::filesystem::path& dir() const { return dir_; }
  int keep() const { return keep_; }

  // Complete checkpoint files (ckpt-<seq>.h5; leftover .tmp files are not), newest first.
  std::vector<CheckpointEntry> list() const;
  // Writes ckpt-<newest seq + 1>.h5: to .tmp, fsync, rename, fsync the directory; then removes
  // leftover .tmp files and all but the newest `keep` checkpoints.
  CheckpointEntry save(const CheckpointData& data);
  // The newest checkpoint that reads and verifies; FileError when there is none.
  LoadedCheckpoint load_newest_valid() const;

 private:
  std::filesystem::path dir_;
  int keep_;
};

}  // namespace shearcell
