#pragma once
// A small RAII wrapper over the HDF5 C API: files, groups, attributes, and datasets that grow
// along their first axis. Every HDF5 failure becomes a shearcell::FileError whose one-line message
// names the file, the object and the operation, e.g.
//   run.h5: dataset /log/walls/t: cannot read (file truncated or corrupted?)
// HDF5's own error printing is switched off the first time a File is opened.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <hdf5.h>

#include "core/error.hpp"

namespace shearcell::h5 {

// Rows [row0, row1) of a dataset fail their Fletcher-32 checksum: the bytes on disk are not the
// ones written. The message names the file, the dataset and the rows; callers that know what the
// rows mean (the run file: their times) add that.
struct ChecksumError : FileError {
  ChecksumError(const std::string& message, std::string dataset_path, std::uint64_t first, std::uint64_t last)
      : FileError(message), dataset(std::move(dataset_path)), row0(first), row1(last) {}
  std::string dataset;
  std::uint64_t row0, row1;
};

// Element types a dataset may hold; the template functions below are instantiated for exactly
// these C++ types: double, std::int32_t, std::uint8_t, std::int64_t, std::uint64_t.
enum class Type { f64, i32, u8, i64, u64 };

template <class T> constexpr Type type_of();
template <> constexpr Type type_of<double>() { return Type::f64; }
template <> constexpr Type type_of<std::int32_t>() { return Type::i32; }
template <> constexpr Type type_of<std::uint8_t>() { return Type::u8; }
template <> constexpr Type type_of<std::int64_t>() { return Type::i64; }
template <> constexpr Type type_of<std::uint64_t>() { return Type::u64; }

// Owns one HDF5 identifier and closes it with the matching H5?close.
class Id {
 public:
  Id() = default;
  explicit Id(hid_t id) : id_(id) {}
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  Id(Id&& o) noexcept : id_(o.id_) { o.id_ = H5I_INVALID_HID; }
  Id& operator=(Id&& o) noexcept;
  ~Id() { reset(); }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset();

 private:
  hid_t id_ = H5I_INVALID_HID;
};

// What every Group and Dataset shares: its identifier, the file name and its path for messages,
// and attributes.
class Object {
 public:
  const std::string& file_name() const { return file_->name; }
  const std::string& path() const { return path_; }
  hid_t id() const { return id_.get(); }

  bool has_attr(const std::string& name) const;
  std::vector<std::string> attr_names() const;  // in name order
  // Writers replace an existing attribute of the same name.
  void set_attr(const std::string& name, int value);
  void set_attr(const std::string& name, std::int64_t value);
  void set_attr(const std::string& name, std::uint64_t value);
  void set_attr(const std::string& name, double value);
  void set_attr(const std::string& name, const std::string& value);  // variable-length UTF-8
  void set_attr(const std::string& name, const char* value) { set_attr(name, std::string(value)); }
  void set_attr(const std::string& name, std::span<const double> values);  // 1-D double array
  // Readers throw FileError naming the attribute when it is missing or of the wrong kind.
  int attr_int(const std::string& name) const;
  std::int64_t attr_int64(const std::string& name) const;
  std::uint64_t attr_uint64(const std::string& name) const;
  double attr_double(const std::string& name) const;
  std::string attr_string(const std::string& name) const;  // fixed- or variable-length
  std::vector<double> attr_doubles(const std::string& name) const;

  // "<file>: <kind> <path>: <what>" — the prefix of every error about this object.
  std::string where() const;

 protected:
  struct FileRef {
    std::string name;
    bool read_only = false;  // opened by open_read: a reader of a file another process may be writing
  };
  Object(std::shared_ptr<const FileRef> file, std::string path, Id id, const char* kind)
      : file_(std::move(file)), path_(std::move(path)), id_(std::move(id)), kind_(kind) {}
  [[noreturn]] void fail(const std::string& what) const;

  std::shared_ptr<const FileRef> file_;
  std::string path_;
  Id id_;
  const char* kind_;

  friend class File;
  friend class Group;
};

// Layout of a dataset that grows along its first axis.
struct DatasetOptions {
  std::vector<hsize_t> row_dims;  // fixed trailing dimensions; empty = 1-D
  hsize_t chunk_rows = 0;         // rows per chunk; 0 = about 64 KiB per chunk
  bool compress = true;           // deflate level 1 + shuffle
  bool checksum = true;           // Fletcher-32 over each stored chunk, verified on every read
  // u8 datasets only: stored as an HDF5 enumeration whose value k is named enum_labels[k]
  // (h5dump and h5py show the names; the values read and written are the same bytes).
  std::vector<std::string> enum_labels = {};
};

class Dataset : public Object {
 public:
  Type type() const { return type_; }
  // The names of an enumeration's values in value order (value k: label k), empty for plain numbers.
  std::vector<std::string> enum_labels() const;
  // Length of the first axis.
  std::uint64_t rows() const;
  // Trailing dimensions (empty for 1-D) and their product, the number of elements per row.
  const std::vector<hsize_t>& row_dims() const { return row_dims_; }
  std::size_t row_size() const { return row_size_; }

  // Appends values.size() / row_size() rows (values.size() must be a multiple of row_size()).
  template <class T> void append(std::span<const T> values);
  template <class T> void append(const std::vector<T>& values) { append(std::span<const T>(values)); }
  // Overwrites rows [i0, i0 + values.size()/row_size()) (the dataset must already be that long).
  template <class T> void write_at(std::uint64_t i0, std::span<const T> values);
  // Rows [i0, i1), flattened row-major; read() is the whole dataset.
  template <class T> std::vector<T> read(std::uint64_t i0, std::uint64_t i1) const;
  template <class T> std::vector<T> read() const { return read<T>(0, rows()); }
  // FileError when rows [i0, i1) claim more bytes (elements of element_size) than the file could
  // hold even compressed: a damaged shape. read() checks this; callers of read_into that size
  // their own buffer from rows() call it first.
  void check_read_size(std::uint64_t i0, std::uint64_t i1, std::size_t element_size) const;
  // Same, into a caller's buffer of at least (i1 - i0) * row_size() elements.
  template <class T> void read_into(std::uint64_t i0, std::uint64_t i1, T* out) const;
  // HDF5 dimension scales (h5py: ds.dims[0][0]): makes this dataset a scale named `name`, and
  // attaches a scale to dimension `dim` of this dataset (the run file's time columns to the others).
  void make_scale(const std::string& name);
  void attach_scale(const Dataset& scale, unsigned dim);
  // The scale attached to dimension `dim`, by its path, or empty.
  std::string attached_scale(unsigned dim) const;
  // Sets the length of the first axis (growing fills with zeros; shrinking drops rows).
  void resize(std::uint64_t rows);
  // Whether the stored chunks carry a Fletcher-32 checksum (files from before 0.2 do not), and the
  // rows per chunk (0: not chunked).
  bool checksummed() const;
  std::uint64_t chunk_rows() const;

  // Where chunk `k` (rows [k c, (k+1) c) for chunk_rows() = c) lies in the file as stored, filters
  // applied: its byte address and size and the mask of filters skipped; size 0 if not allocated.
  struct ChunkLocation {
    std::uint64_t address = 0, size = 0;
    std::uint32_t filter_mask = 0;
  };
  ChunkLocation chunk_location(std::uint64_t k) const;
  // Stores chunk `k` as given (bytes already filtered, as read from another file of the same
  // layout); the dataset must already reach that chunk.
  void write_raw_chunk(std::uint64_t k, std::uint32_t filter_mask, std::span<const unsigned char> bytes);

 private:
  Dataset(std::shared_ptr<const FileRef> file, std::string path, Id id);
  // The type values are read and written as: the native type of T, or for an enumeration (u8
  // only) its native enumeration type (HDF5 converts no enumeration to plain integers).
  template <class T> hid_t memory_type() const;
  Type type_;
  Id enum_memory_type_;  // valid for an enumeration
  std::vector<hsize_t> row_dims_;
  std::size_t row_size_ = 1;
  bool extendable_ = false;
  friend class Group;
  friend class File;
};

class Group : public Object {
 public:
  bool has(const std::string& name) const;  // a direct child (group or dataset)
  bool is_group(const std::string& name) const;  // a direct child that is a group
  std::vector<std::string> children() const;
  Group create_group(const std::string& name);
  Group open_group(const std::string& name) const;
  Group require_group(const std::string& name);  // open, or create if missing

  // An empty dataset that grows along its first axis (chunked, extendable, see DatasetOptions).
  template <class T> Dataset create_dataset(const std::string& name, const DatasetOptions& options = {});
  // A fixed-size dataset holding `values` (dims: empty = 1-D of values.size()): one chunk with a
  // Fletcher-32 checksum, or contiguous without one (checksum = false, or no values).
  template <class T>
  Dataset write_dataset(const std::string& name, std::span<const T> values, std::vector<hsize_t> dims = {},
                        bool checksum = true);
  template <class T>
  Dataset write_dataset(const std::string& name, const std::vector<T>& values, std::vector<hsize_t> dims = {},
                        bool checksum = true) {
    return write_dataset<T>(name, std::span<const T>(values), std::move(dims), checksum);
  }
  Dataset open_dataset(const std::string& name) const;
  void remove(const std::string& name);

 private:
  using Object::Object;
  std::string child_path(const std::string& name) const;
  friend class File;
};

class File {
 public:
  // Creates (truncating any existing file) for reading and writing.
  static File create(const std::filesystem::path& path);
  // A reader sees the file as of one completed flush of its writer, even while another process
  // goes on writing it: the open waits out a flush being committed and loads every object's
  // metadata before the writer may commit the next (docs/run-file.md, "Reading a live run").
  static File open_read(const std::filesystem::path& path);
  static File open_write(const std::filesystem::path& path);
  // For salvaging a damaged file (shearcell repair): read-only, opens a file cut short at its end
  // (HDF5 refuses those), and any read of bytes past the end fails instead of returning zeros.
  static File open_salvage(const std::filesystem::path& path);

  const std::string& name() const { return ref_->name; }
  bool writable() const { return writable_; }
  Group& root() { return *root_; }
  const Group& root() const { return *root_; }
  // Group or dataset by absolute or root-relative path, e.g. "log/walls" or "/log/walls/t".
  Group group(const std::string& path) const;
  Dataset dataset(const std::string& path) const;
  bool exists(const std::string& path) const;

  // Writes every buffered byte to the operating system (H5Fflush) ...
  void flush();
  // ... and, with sync, also to the disk (fsync), so a power cut keeps it too.
  void flush_and_sync();
  // Closes now (also done by the destructor, which cannot report errors).
  void close();

 private:
  File(std::shared_ptr<const Object::FileRef> ref, Id id, bool writable);
  std::shared_ptr<const Object::FileRef> ref_;
  Id id_;
  std::unique_ptr<Group> root_;
  bool writable_ = false;
};

// The flush journal FILE.journal next to a file: none, complete (a flush a kill interrupted after
// its journal was written: the next writer finishes it, readers read through it), or incomplete
// (a flush killed before its journal was complete: ignored, the file is as of the flush before).
enum class JournalState { none, complete, incomplete };
JournalState journal_state(const std::filesystem::path& file);

// True when SHEARCELL_NO_FSYNC is set (and not 0): syncing is skipped.
bool fsync_disabled();

// fsync a file or a directory by path; FileError on failure.
void sync_path(const std::filesystem::path& path);

}  // namespace shearcell::h5
