#include "checkpoints/h5.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <chrono>
#include <system_error>
#include <thread>

#include "engine/core/error.hpp"

namespace shearcell::h5 {

namespace {

// HDF5 prints its error stack to stderr by default; we report through exceptions instead.
void silence_hdf5() {
  static const bool silenced = [] {
    // No library shutdown at exit: after a close that failed (disk full), HDF5 1.10 keeps the
    // file's identifier pointing at freed memory and its exit handler crashes on it. Every file
    // is closed explicitly before exit anyway.
    H5dont_atexit();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)silenced;
}

// What HDF5 recorded about the last failure, read before any other call clears the stack.
struct Failure {
  bool truncated = false;
  bool locked = false;    // a lock call failed because another process holds the lock
  bool checksum = false;  // a chunk failed its Fletcher-32 checksum
  int sys_errno = 0;      // the operating system's error, when a file driver reported one
  std::string detail;     // the innermost description
};

herr_t collect_error(unsigned, const H5E_error2_t* e, void* data) {
  auto& f = *static_cast<Failure*>(data);
  if (e->min_num == H5E_TRUNCATED) f.truncated = true;
  if (e->desc) {
    std::string d = e->desc;
    // File drivers report "..., errno = 28, error message = 'No space left on device', ...".
    const std::size_t at = d.find("errno = ");
    const int err = at != std::string::npos ? std::atoi(d.c_str() + at + 8) : 0;
    if (err != 0 && f.sys_errno == 0) f.sys_errno = err;
    // Only a lock refused by its holder is a lock: "superblock" contains "lock" too.
    if (e->min_num == H5E_CANTLOCKFILE && (err == EWOULDBLOCK || err == EAGAIN)) f.locked = true;
    if (d.find("Fletcher32") != std::string::npos) f.checksum = true;
    f.detail = d;
  }
  return 0;
}

Failure last_failure() {
  Failure f;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, collect_error, &f);
  H5Eclear2(H5E_DEFAULT);
  return f;
}

hid_t native_type(Type t) {
  switch (t) {
    case Type::f64: return H5T_NATIVE_DOUBLE;
    case Type::i32: return H5T_NATIVE_INT32;
    case Type::u8: return H5T_NATIVE_UINT8;
    case Type::i64: return H5T_NATIVE_INT64;
    case Type::u64: return H5T_NATIVE_UINT64;
  }
  return H5I_INVALID_HID;
}

hid_t file_type(Type t) {
  switch (t) {
    case Type::f64: return H5T_IEEE_F64LE;
    case Type::i32: return H5T_STD_I32LE;
    case Type::u8: return H5T_STD_U8LE;
    case Type::i64: return H5T_STD_I64LE;
    case Type::u64: return H5T_STD_U64LE;
  }
  return H5I_INVALID_HID;
}

std::size_t type_size(Type t) {
  switch (t) {
    case Type::f64: case Type::i64: case Type::u64: return 8;
    case Type::i32: return 4;
    case Type::u8: return 1;
  }
  return 1;
}

const char* type_name(Type t) {
  switch (t) {
    case Type::f64: return "f64";
    case Type::i32: return "i32";
    case Type::u8: return "u8";
    case Type::i64: return "i64";
    case Type::u64: return "u64";
  }
  return "?";
}

std::size_t product(const std::vector<hsize_t>& dims) {
  return std::accumulate(dims.begin(), dims.end(), std::size_t{1},
                         [](std::size_t a, hsize_t b) { return a * static_cast<std::size_t>(b); });
}

std::string hint_for(const Failure& f, const char* fallback) {
  if (f.truncated) return " (file truncated)";
  if (f.locked) return " (file is locked: is another program writing it?)";
  if (f.checksum) return " (fails its checksum: the data is damaged on disk)";
  if (f.sys_errno != 0) return std::string(" (") + std::strerror(f.sys_errno) + ")";
  if (fallback) return std::string(" (") + fallback + ")";
  if (!f.detail.empty()) return " (HDF5: " + f.detail + ")";
  return "";
}

[[noreturn]] void fail_file(const std::string& file, const std::string& what) {
  throw FileError(file + ": " + what);
}

// The commit lock of a file's writer (see the journaling driver below): held shared while a reader
// opens, exclusive while the writer commits a flush into bytes a reader may already rely on.
class CommitLock {
 public:
  // Waits up to max_wait seconds for the lock (shared: F_RDLCK, exclusive: F_WRLCK) on `fd`.
  CommitLock(int fd, short type, double max_wait);
  // The same on a descriptor of its own for `path` (readers).
  CommitLock(const std::string& path, short type, double max_wait);
  ~CommitLock();
  CommitLock(const CommitLock&) = delete;
  CommitLock& operator=(const CommitLock&) = delete;

 private:
  void acquire(short type, double max_wait);
  int fd_ = -1;
  bool own_fd_ = false;
  bool held_ = false;
};

// How long a reader waits for a flush to be committed, and a writer for readers to finish
// opening, before going on without the lock (a stopped process must not stall the other for ever).
constexpr double kReaderWait = 60.0;
constexpr double kWriterWait = 60.0;

}  // namespace

// ---------------------------------------------------------------------------------------- Id

Id& Id::operator=(Id&& o) noexcept {
  if (this != &o) {
    reset();
    id_ = o.id_;
    o.id_ = H5I_INVALID_HID;
  }
  return *this;
}

void Id::reset() {
  if (id_ < 0) return;
  switch (H5Iget_type(id_)) {
    case H5I_FILE: H5Fclose(id_); break;
    case H5I_GROUP: H5Gclose(id_); break;
    case H5I_DATASET: H5Dclose(id_); break;
    case H5I_ATTR: H5Aclose(id_); break;
    case H5I_DATASPACE: H5Sclose(id_); break;
    case H5I_DATATYPE: H5Tclose(id_); break;
    case H5I_GENPROP_LST: H5Pclose(id_); break;
    default: break;
  }
  id_ = H5I_INVALID_HID;
}

// ------------------------------------------------------------------------------------ Object

std::string Object::where() const {
  return path_ == "/" ? file_->name : file_->name + ": " + kind_ + " " + path_;
}

void Object::fail(const std::string& what) const { throw FileError(where() + ": " + what); }

bool Object::has_attr(const std::string& name) const {
  htri_t r = H5Aexists(id(), name.c_str());
  if (r < 0) fail("cannot look up attribute " + name + hint_for(last_failure(), nullptr));
  return r > 0;
}

namespace {
herr_t collect_attr_name(hid_t, const char* name, const H5A_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->emplace_back(name);
  return 0;
}
}  // namespace

std::vector<std::string> Object::attr_names() const {
  std::vector<std::string> names;
  hsize_t idx = 0;
  if (H5Aiterate2(id(), H5_INDEX_NAME, H5_ITER_INC, &idx, collect_attr_name, &names) < 0)
    fail("cannot list its attributes" + hint_for(last_failure(), "file truncated or corrupted?"));
  return names;
}

namespace {

// Creates attribute `name` on `obj` (replacing one of the same name) and writes `data`.
void write_attr(const Object& obj, const std::string& name, hid_t ftype, hid_t mtype, hid_t space,
                const void* data) {
  htri_t exists = H5Aexists(obj.id(), name.c_str());
  if (exists > 0 && H5Adelete(obj.id(), name.c_str()) < 0) exists = -1;
  if (exists < 0)
    throw FileError(obj.where() + ": cannot replace attribute " + name + hint_for(last_failure(), nullptr));
  Id attr(H5Acreate2(obj.id(), name.c_str(), ftype, space, H5P_DEFAULT, H5P_DEFAULT));
  if (!attr.valid() || (data && H5Awrite(attr.get(), mtype, data) < 0))
    throw FileError(obj.where() + ": cannot write attribute " + name + hint_for(last_failure(), nullptr));
}

void write_scalar_attr(const Object& obj, const std::string& name, Type t, const void* data) {
  Id space(H5Screate(H5S_SCALAR));
  write_attr(obj, name, file_type(t), native_type(t), space.get(), data);
}

Id open_attr(const Object& obj, const std::string& name) {
  htri_t exists = H5Aexists(obj.id(), name.c_str());
  if (exists == 0) throw FileError(obj.where() + ": attribute " + name + " is missing");
  Id attr(exists > 0 ? H5Aopen(obj.id(), name.c_str(), H5P_DEFAULT) : H5I_INVALID_HID);
  if (!attr.valid())
    throw FileError(obj.where() + ": cannot open attribute " + name +
                    hint_for(last_failure(), "file truncated or corrupted?"));
  return attr;
}

std::size_t attr_elements(const Object& obj, const std::string& name, hid_t attr) {
  Id space(H5Aget_space(attr));
  hssize_t n = space.valid() ? H5Sget_simple_extent_npoints(space.get()) : -1;
  if (n < 0) throw FileError(obj.where() + ": cannot read attribute " + name + hint_for(last_failure(), nullptr));
  return static_cast<std::size_t>(n);
}

// Reads a single-element numeric attribute whose stored class must be one of `classes`.
template <class T>
T read_scalar_attr(const Object& obj, const std::string& name, std::initializer_list<H5T_class_t> classes,
                   const char* expected) {
  Id attr = open_attr(obj, name);
  Id type(H5Aget_type(attr.get()));
  H5T_class_t cls = type.valid() ? H5Tget_class(type.get()) : H5T_NO_CLASS;
  if (std::find(classes.begin(), classes.end(), cls) == classes.end())
    throw FileError(obj.where() + ": attribute " + name + " is not " + expected);
  if (attr_elements(obj, name, attr.get()) != 1)
    throw FileError(obj.where() + ": attribute " + name + " is not a single value");
  T value{};
  if (H5Aread(attr.get(), native_type(type_of<T>()), &value) < 0)
    throw FileError(obj.where() + ": cannot read attribute " + name +
                    hint_for(last_failure(), "value out of range?"));
  return value;
}

}  // namespace

void Object::set_attr(const std::string& name, int value) {
  const std::int32_t v = value;
  write_scalar_attr(*this, name, Type::i32, &v);
}
void Object::set_attr(const std::string& name, std::int64_t value) {
  write_scalar_attr(*this, name, Type::i64, &value);
}
void Object::set_attr(const std::string& name, std::uint64_t value) {
  write_scalar_attr(*this, name, Type::u64, &value);
}
void Object::set_attr(const std::string& name, double value) {
  write_scalar_attr(*this, name, Type::f64, &value);
}

void Object::set_attr(const std::string& name, const std::string& value) {
  Id type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  Id space(H5Screate(H5S_SCALAR));
  const char* p = value.c_str();
  write_attr(*this, name, type.get(), type.get(), space.get(), &p);
}

void Object::set_attr(const std::string& name, std::span<const double> values) {
  const hsize_t n = values.size();
  Id space(n == 0 ? H5Screate(H5S_NULL) : H5Screate_simple(1, &n, nullptr));
  write_attr(*this, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, space.get(), n == 0 ? nullptr : values.data());
}

int Object::attr_int(const std::string& name) const {
  return read_scalar_attr<std::int32_t>(*this, name, {H5T_INTEGER}, "an integer");
}
std::int64_t Object::attr_int64(const std::string& name) const {
  return read_scalar_attr<std::int64_t>(*this, name, {H5T_INTEGER}, "an integer");
}
std::uint64_t Object::attr_uint64(const std::string& name) const {
  return read_scalar_attr<std::uint64_t>(*this, name, {H5T_INTEGER}, "an integer");
}
double Object::attr_double(const std::string& name) const {
  return read_scalar_attr<double>(*this, name, {H5T_FLOAT, H5T_INTEGER}, "a number");
}

std::string Object::attr_string(const std::string& name) const {
  Id attr = open_attr(*this, name);
  Id type(H5Aget_type(attr.get()));
  if (!type.valid() || H5Tget_class(type.get()) != H5T_STRING) fail("attribute " + name + " is not a string");
  if (attr_elements(*this, name, attr.get()) != 1) fail("attribute " + name + " is not a single string");
  const htri_t variable = H5Tis_variable_str(type.get());
  Id mem(H5Tcopy(H5T_C_S1));
  if (variable > 0) {
    H5Tset_size(mem.get(), H5T_VARIABLE);
    H5Tset_cset(mem.get(), H5Tget_cset(type.get()));
    char* p = nullptr;
    if (H5Aread(attr.get(), mem.get(), &p) < 0)
      fail("cannot read attribute " + name + hint_for(last_failure(), "file truncated or corrupted?"));
    std::string s = p ? p : "";
    H5free_memory(p);
    return s;
  }
  const std::size_t size = H5Tget_size(type.get());
  H5Tset_size(mem.get(), size);
  H5Tset_strpad(mem.get(), H5T_STR_NULLPAD);
  std::string s(size, '\0');
  if (size > 0 && H5Aread(attr.get(), mem.get(), s.data()) < 0)
    fail("cannot read attribute " + name + hint_for(last_failure(), "file truncated or corrupted?"));
  s.resize(std::strlen(s.c_str()));
  return s;
}

std::vector<double> Object::attr_doubles(const std::string& name) const {
  Id attr = open_attr(*this, name);
  Id type(H5Aget_type(attr.get()));
  H5T_class_t cls = type.valid() ? H5Tget_class(type.get()) : H5T_NO_CLASS;
  if (cls != H5T_FLOAT && cls != H5T_INTEGER) fail("attribute " + name + " is not numeric");
  std::vector<double> v(attr_elements(*this, name, attr.get()));
  if (!v.empty() && H5Aread(attr.get(), H5T_NATIVE_DOUBLE, v.data()) < 0)
    fail("cannot read attribute " + name + hint_for(last_failure(), "file truncated or corrupted?"));
  return v;
}

// ----------------------------------------------------------------------------------- Dataset

Dataset::Dataset(std::shared_ptr<const FileRef> file, std::string path, Id id)
    : Object(std::move(file), std::move(path), std::move(id), "dataset") {
  Id type(H5Dget_type(this->id()));
  const H5T_class_t cls = type.valid() ? H5Tget_class(type.get()) : H5T_NO_CLASS;
  if (cls == H5T_FLOAT) {
    type_ = Type::f64;
  } else if (cls == H5T_INTEGER) {
    const std::size_t size = H5Tget_size(type.get());
    const bool sign = H5Tget_sign(type.get()) == H5T_SGN_2;
    if (sign)
      type_ = size <= 4 ? Type::i32 : Type::i64;
    else
      type_ = size == 1 ? Type::u8 : size <= 4 ? Type::i64 : Type::u64;
  } else {
    fail("unsupported element type (expected numbers)");
  }
  Id space(H5Dget_space(this->id()));
  const int rank = space.valid() ? H5Sget_simple_extent_ndims(space.get()) : -1;
  if (rank < 0) fail("cannot read its shape" + hint_for(last_failure(), "file truncated or corrupted?"));
  if (rank > 0) {
    std::vector<hsize_t> dims(rank), maxdims(rank);
    H5Sget_simple_extent_dims(space.get(), dims.data(), maxdims.data());
    row_dims_.assign(dims.begin() + 1, dims.end());
    row_size_ = 1;
    for (hsize_t d : row_dims_)
      if (__builtin_mul_overflow(row_size_, static_cast<std::size_t>(d), &row_size_))
        fail("its shape claims more values than memory can hold (file corrupted?)");
  }
  Id dcpl(H5Dget_create_plist(this->id()));
  // Chunked with an unlimited first axis (fixed datasets are one chunk too, for their checksum).
  hsize_t first_max = 0;
  if (rank > 0) {
    std::vector<hsize_t> dims(rank), maxdims(rank);
    H5Sget_simple_extent_dims(space.get(), dims.data(), maxdims.data());
    first_max = maxdims[0];
  }
  extendable_ = rank > 0 && dcpl.valid() && H5Pget_layout(dcpl.get()) == H5D_CHUNKED && first_max == H5S_UNLIMITED;
}

std::uint64_t Dataset::rows() const {
  Id space(H5Dget_space(id()));
  const int rank = space.valid() ? H5Sget_simple_extent_ndims(space.get()) : -1;
  if (rank < 0) fail("cannot read its length" + hint_for(last_failure(), "file truncated or corrupted?"));
  if (rank == 0) return 1;
  std::vector<hsize_t> dims(rank);
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return dims[0];
}

namespace {

// File and memory dataspaces selecting rows [i0, i0 + n) of a dataset with the given row dims.
struct Selection {
  Id file_space, mem_space;
};

Selection select_rows(hid_t dataset, const std::vector<hsize_t>& row_dims, std::uint64_t i0, std::uint64_t n) {
  Selection s;
  s.file_space = Id(H5Dget_space(dataset));
  if (!s.file_space.valid()) return s;
  std::vector<hsize_t> start(row_dims.size() + 1, 0), count(row_dims.size() + 1);
  start[0] = i0;
  count[0] = n;
  std::copy(row_dims.begin(), row_dims.end(), count.begin() + 1);
  if (H5Sselect_hyperslab(s.file_space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr) < 0) {
    s.file_space.reset();
    return s;
  }
  s.mem_space = Id(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr));
  return s;
}

}  // namespace

template <class T> void Dataset::append(std::span<const T> values) {
  if (values.empty()) return;
  if (!extendable_) fail("cannot append (not an extendable dataset)");
  if (values.size() % row_size_ != 0)
    fail("cannot append " + std::to_string(values.size()) + " values (not a multiple of the row size " +
         std::to_string(row_size_) + ")");
  const std::uint64_t n0 = rows();
  const std::uint64_t n = values.size() / row_size_;
  resize(n0 + n);
  write_at(n0, values);
}

template <class T> void Dataset::write_at(std::uint64_t i0, std::span<const T> values) {
  if (values.empty()) return;
  if (values.size() % row_size_ != 0)
    fail("cannot write " + std::to_string(values.size()) + " values (not a multiple of the row size " +
         std::to_string(row_size_) + ")");
  const std::uint64_t n = values.size() / row_size_;
  const std::uint64_t len = rows();
  if (i0 + n > len)
    fail("cannot write rows [" + std::to_string(i0) + ", " + std::to_string(i0 + n) + ") (length " +
         std::to_string(len) + ")");
  Selection s = select_rows(id(), row_dims_, i0, n);
  if (!s.mem_space.valid() ||
      H5Dwrite(id(), native_type(type_of<T>()), s.mem_space.get(), s.file_space.get(), H5P_DEFAULT, values.data()) < 0)
    fail("cannot write" + hint_for(last_failure(), nullptr));
}

namespace {

// Reads rows [i0, i1) of `dataset` into `out`; the failure (if any) is left in `failure`.
template <class T>
bool read_rows(hid_t dataset, const std::vector<hsize_t>& row_dims, std::uint64_t i0, std::uint64_t i1, T* out,
               Failure& failure) {
  Id space(H5Dget_space(dataset));
  const bool scalar = space.valid() && H5Sget_simple_extent_ndims(space.get()) == 0;
  // The selection lives until the failure is read: closing an identifier clears HDF5's error stack.
  Selection s;
  herr_t r;
  if (scalar) {
    r = H5Dread(dataset, native_type(type_of<T>()), H5S_ALL, H5S_ALL, H5P_DEFAULT, out);
  } else {
    s = select_rows(dataset, row_dims, i0, i1 - i0);
    r = s.mem_space.valid()
            ? H5Dread(dataset, native_type(type_of<T>()), s.mem_space.get(), s.file_space.get(), H5P_DEFAULT, out)
            : -1;
  }
  if (r >= 0) return true;
  failure = last_failure();
  return false;
}

}  // namespace

template <class T> void Dataset::read_into(std::uint64_t i0, std::uint64_t i1, T* out) const {
  const std::uint64_t len = rows();
  if (i0 > i1 || i1 > len)
    fail("cannot read rows [" + std::to_string(i0) + ", " + std::to_string(i1) + ") (length " +
         std::to_string(len) + ")");
  if (i0 == i1 || row_size_ == 0) return;
  Failure failure;
  if (read_rows(id(), row_dims_, i0, i1, out, failure)) return;
  if (file_->read_only) {
    // A writer may have been committing a flush into the rewritten last chunk of a column just
    // then: read again once no commit is under way (the chunk is whole again, its first rows
    // unchanged) before calling the data damaged.
    CommitLock wait(file_->name, F_RDLCK, kReaderWait);
    if (read_rows(id(), row_dims_, i0, i1, out, failure)) return;
  }
  if (failure.checksum) {
    // Name the first chunk that fails, not the whole request.
    const std::uint64_t step = std::max<std::uint64_t>(chunk_rows(), 1);
    std::vector<T> probe;
    for (std::uint64_t c0 = i0 / step * step; c0 < i1; c0 += step) {
      const std::uint64_t a = std::max(c0, i0), b = std::min(c0 + step, i1);
      probe.resize((b - a) * row_size_);
      Failure f;
      if (read_rows(id(), row_dims_, a, b, probe.data(), f) || !f.checksum) continue;
      throw ChecksumError(where() + ": rows [" + std::to_string(c0) + ", " + std::to_string(std::min(c0 + step, len)) +
                              ") fail their checksum (the data is damaged on disk)",
                          path_, c0, std::min(c0 + step, len));
    }
    throw ChecksumError(where() + ": rows [" + std::to_string(i0) + ", " + std::to_string(i1) +
                            ") fail their checksum (the data is damaged on disk)",
                        path_, i0, i1);
  }
  fail("cannot read" + hint_for(failure, "file truncated or corrupted?"));
}

Dataset::ChunkLocation Dataset::chunk_location(std::uint64_t k) const {
  const std::uint64_t c = chunk_rows();
  if (c == 0) fail("has no chunks (not a chunked dataset)");
  std::vector<hsize_t> offset(row_dims_.size() + 1, 0);
  offset[0] = k * c;
  unsigned mask = 0;
  haddr_t addr = HADDR_UNDEF;
  hsize_t size = 0;
  if (H5Dget_chunk_info_by_coord(id(), offset.data(), &mask, &addr, &size) < 0)
    fail("cannot locate chunk " + std::to_string(k) + hint_for(last_failure(), "file truncated or corrupted?"));
  ChunkLocation loc;
  if (addr != HADDR_UNDEF) loc = {static_cast<std::uint64_t>(addr), static_cast<std::uint64_t>(size), mask};
  return loc;
}

void Dataset::write_raw_chunk(std::uint64_t k, std::uint32_t filter_mask, std::span<const unsigned char> bytes) {
  const std::uint64_t c = chunk_rows();
  if (c == 0) fail("has no chunks (not a chunked dataset)");
  std::vector<hsize_t> offset(row_dims_.size() + 1, 0);
  offset[0] = k * c;
  if (H5Dwrite_chunk(id(), H5P_DEFAULT, filter_mask, offset.data(), bytes.size(), bytes.data()) < 0)
    fail("cannot write chunk " + std::to_string(k) + hint_for(last_failure(), nullptr));
}

bool Dataset::checksummed() const {
  Id dcpl(H5Dget_create_plist(id()));
  if (!dcpl.valid()) return false;
  const int n = H5Pget_nfilters(dcpl.get());
  for (int i = 0; i < n; ++i) {
    unsigned flags = 0, config = 0;
    std::size_t nvalues = 0;
    if (H5Pget_filter2(dcpl.get(), static_cast<unsigned>(i), &flags, &nvalues, nullptr, 0, nullptr, &config) ==
        H5Z_FILTER_FLETCHER32)
      return true;
  }
  H5Eclear2(H5E_DEFAULT);
  return false;
}

std::uint64_t Dataset::chunk_rows() const {
  Id dcpl(H5Dget_create_plist(id()));
  if (!dcpl.valid() || H5Pget_layout(dcpl.get()) != H5D_CHUNKED) return 0;
  std::vector<hsize_t> dims(row_dims_.size() + 1);
  if (H5Pget_chunk(dcpl.get(), static_cast<int>(dims.size()), dims.data()) < 0) {
    H5Eclear2(H5E_DEFAULT);
    return 0;
  }
  return dims[0];
}

void Dataset::check_read_size(std::uint64_t i0, std::uint64_t i1, std::size_t element_size) const {
  if (i1 <= i0 || row_size_ == 0) return;
  // A damaged or hostile shape can claim any number of values in a small file; refuse before
  // allocating. Stored data cannot expand by more than deflate's limit (1032:1) plus one chunk.
  std::size_t bytes = 0;
  const bool overflow = __builtin_mul_overflow(static_cast<std::size_t>(i1 - i0), row_size_, &bytes) ||
                        __builtin_mul_overflow(bytes, element_size, &bytes);
  hsize_t file_size = 0;
  Id file(H5Iget_file_id(id()));
  if (!file.valid() || H5Fget_filesize(file.get(), &file_size) < 0) {
    H5Eclear2(H5E_DEFAULT);
    file_size = std::numeric_limits<hsize_t>::max() / 2048;
  }
  const long double limit = 1100.0L * static_cast<long double>(file_size) + (1 << 20);
  if (overflow || static_cast<long double>(bytes) > limit)
    fail("claims " + std::to_string(i1 - i0) + " rows of " + std::to_string(row_size_) +
         " values, more than the file can hold (file truncated or corrupted?)");
}

template <class T> std::vector<T> Dataset::read(std::uint64_t i0, std::uint64_t i1) const {
  check_read_size(i0, i1, sizeof(T));
  std::vector<T> v(i1 >= i0 ? (i1 - i0) * row_size_ : 0);
  read_into(i0, i1, v.data());
  return v;
}

void Dataset::resize(std::uint64_t n) {
  if (!extendable_) fail("cannot resize (not an extendable dataset)");
  // Shrinking visits every chunk of the rows cut: a damaged shape claiming far more rows than the
  // file holds (2^62 in a few kB) would keep HDF5 at it for ever. Those rows cannot be in the file.
  const std::uint64_t now = rows();
  if (n < now) {
    Id type(H5Dget_type(id()));
    const std::size_t element = type.valid() ? std::max<std::size_t>(H5Tget_size(type.get()), 1) : 1;
    check_read_size(n, now, element);
  }
  std::vector<hsize_t> dims(row_dims_.size() + 1);
  dims[0] = n;
  std::copy(row_dims_.begin(), row_dims_.end(), dims.begin() + 1);
  if (H5Dset_extent(id(), dims.data()) < 0)
    fail("cannot resize to " + std::to_string(n) + " rows" + hint_for(last_failure(), nullptr));
}

#define SHEARCELL_H5_INSTANTIATE(T)                                                    \
  template void Dataset::append<T>(std::span<const T>);                                \
  template void Dataset::write_at<T>(std::uint64_t, std::span<const T>);               \
  template void Dataset::read_into<T>(std::uint64_t, std::uint64_t, T*) const;         \
  template std::vector<T> Dataset::read<T>(std::uint64_t, std::uint64_t) const;        \
  template Dataset Group::create_dataset<T>(const std::string&, const DatasetOptions&); \
  template Dataset Group::write_dataset<T>(const std::string&, std::span<const T>, std::vector<hsize_t>, bool);

// ------------------------------------------------------------------------------------- Group

std::string Group::child_path(const std::string& name) const {
  return path_ == "/" ? "/" + name : path_ + "/" + name;
}

bool Group::has(const std::string& name) const {
  htri_t r = H5Lexists(id(), name.c_str(), H5P_DEFAULT);
  if (r < 0) fail("cannot look up " + name + hint_for(last_failure(), "file truncated or corrupted?"));
  return r > 0;
}

bool Group::is_group(const std::string& name) const {
  if (!has(name)) return false;
  H5O_info_t info;
  if (H5Oget_info_by_name(id(), name.c_str(), &info, H5P_DEFAULT) < 0)
    fail("cannot look up " + name + hint_for(last_failure(), "file truncated or corrupted?"));
  return info.type == H5O_TYPE_GROUP;
}

namespace {
herr_t collect_name(hid_t, const char* name, const H5L_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->emplace_back(name);
  return 0;
}
}  // namespace

std::vector<std::string> Group::children() const {
  std::vector<std::string> names;
  if (H5Literate(id(), H5_INDEX_NAME, H5_ITER_INC, nullptr, collect_name, &names) < 0)
    fail("cannot list its members" + hint_for(last_failure(), "file truncated or corrupted?"));
  return names;
}

Group Group::create_group(const std::string& name) {
  Id g(H5Gcreate2(id(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  if (!g.valid()) fail("cannot create group " + name + hint_for(last_failure(), nullptr));
  return Group(file_, child_path(name), std::move(g), "group");
}

Group Group::open_group(const std::string& name) const {
  if (!has(name)) throw FileError(file_->name + ": group " + child_path(name) + " is missing");
  Id g(H5Gopen2(id(), name.c_str(), H5P_DEFAULT));
  if (!g.valid())
    throw FileError(file_->name + ": group " + child_path(name) + ": cannot open" +
                    hint_for(last_failure(), "not a group, or file truncated or corrupted?"));
  return Group(file_, child_path(name), std::move(g), "group");
}

Group Group::require_group(const std::string& name) { return has(name) ? open_group(name) : create_group(name); }

template <class T> Dataset Group::create_dataset(const std::string& name, const DatasetOptions& options) {
  const Type t = type_of<T>();
  std::vector<hsize_t> dims{0}, maxdims{H5S_UNLIMITED}, chunk{options.chunk_rows};
  for (hsize_t d : options.row_dims) {
    dims.push_back(d);
    maxdims.push_back(d);
    chunk.push_back(d);
  }
  const std::size_t row_bytes = product(options.row_dims) * type_size(t);
  if (chunk[0] == 0) chunk[0] = std::max<std::size_t>(1, 65536 / std::max<std::size_t>(1, row_bytes));
  Id space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims.data()));
  Id dcpl(H5Pcreate(H5P_DATASET_CREATE));
  bool ok = space.valid() && dcpl.valid() && H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()) >= 0;
  if (ok && options.compress) ok = H5Pset_shuffle(dcpl.get()) >= 0 && H5Pset_deflate(dcpl.get(), 1) >= 0;
  // The checksum last in the pipeline: it covers the bytes as stored.
  if (ok && options.checksum) ok = H5Pset_fletcher32(dcpl.get()) >= 0;
  Id ds(ok ? H5Dcreate2(id(), name.c_str(), file_type(t), space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT)
           : H5I_INVALID_HID);
  if (!ds.valid())
    throw FileError(file_->name + ": dataset " + child_path(name) + ": cannot create (" + type_name(t) + ")" +
                    hint_for(last_failure(), nullptr));
  return Dataset(file_, child_path(name), std::move(ds));
}

template <class T>
Dataset Group::write_dataset(const std::string& name, std::span<const T> values, std::vector<hsize_t> dims,
                             bool checksum) {
  const Type t = type_of<T>();
  if (dims.empty()) dims.push_back(values.size());
  if (product(dims) != values.size())
    throw FileError(file_->name + ": dataset " + child_path(name) + ": cannot create (" +
                    std::to_string(values.size()) + " values do not fill the given shape)");
  Id space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr));
  // One chunk holding everything, so that the Fletcher-32 filter can cover it (HDF5 checksums
  // chunks only; a chunk is limited to 4 GiB).
  Id dcpl(H5Pcreate(H5P_DATASET_CREATE));
  if (checksum && !values.empty() && values.size() * type_size(t) < (std::size_t{1} << 32) &&
      (H5Pset_chunk(dcpl.get(), static_cast<int>(dims.size()), dims.data()) < 0 || H5Pset_fletcher32(dcpl.get()) < 0))
    throw FileError(file_->name + ": dataset " + child_path(name) + ": cannot create (" + type_name(t) + ")" +
                    hint_for(last_failure(), nullptr));
  Id ds(space.valid() ? H5Dcreate2(id(), name.c_str(), file_type(t), space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT)
                      : H5I_INVALID_HID);
  if (!ds.valid())
    throw FileError(file_->name + ": dataset " + child_path(name) + ": cannot create (" + type_name(t) + ")" +
                    hint_for(last_failure(), nullptr));
  if (!values.empty() && H5Dwrite(ds.get(), native_type(t), H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0)
    throw FileError(file_->name + ": dataset " + child_path(name) + ": cannot write" +
                    hint_for(last_failure(), nullptr));
  return Dataset(file_, child_path(name), std::move(ds));
}

Dataset Group::open_dataset(const std::string& name) const {
  if (!has(name)) throw FileError(file_->name + ": dataset " + child_path(name) + " is missing");
  Id ds(H5Dopen2(id(), name.c_str(), H5P_DEFAULT));
  if (!ds.valid())
    throw FileError(file_->name + ": dataset " + child_path(name) + ": cannot open" +
                    hint_for(last_failure(), "not a dataset, or file truncated or corrupted?"));
  return Dataset(file_, child_path(name), std::move(ds));
}

void Group::remove(const std::string& name) {
  if (H5Ldelete(id(), name.c_str(), H5P_DEFAULT) < 0)
    fail("cannot remove " + name + hint_for(last_failure(), nullptr));
}

SHEARCELL_H5_INSTANTIATE(double)
SHEARCELL_H5_INSTANTIATE(std::int32_t)
SHEARCELL_H5_INSTANTIATE(std::uint8_t)
SHEARCELL_H5_INSTANTIATE(std::int64_t)
SHEARCELL_H5_INSTANTIATE(std::uint64_t)
#undef SHEARCELL_H5_INSTANTIATE

// -------------------------------------------------------------------------------------- File

// ------------------------------------------------------------------- journaling file driver
//
// A POSIX file driver (like HDF5's sec2) that never overwrites, outside a journal, a byte that
// the file's last completed flush may reference. Writes to bytes below the "committed" end (the
// file's size at open, then its end of allocation after every completed flush) are kept in
// memory, page by page, and read back from there. When HDF5 finishes a flush (the driver's flush
// callback runs after every metadata write of H5Fflush and H5Fclose), the driver
//   1. fsyncs the file (the new data above the committed end is durable),
//   2. writes those pages to FILE.journal with a checksum, fsyncs it,
//   3. writes the pages into the file, fsyncs it, and
//   4. removes the journal.
// A process killed before step 2 is complete leaves the file as of its previous flush (plus
// unreferenced bytes at the end); one killed after it leaves a complete journal, which the next
// open applies (a writer) or reads through (a reader). Every fsync obeys SHEARCELL_NO_FSYNC.
namespace {

constexpr std::uint64_t kPage = 4096;
constexpr char kJournalMagic[8] = {'S', 'H', 'J', 'R', 'N', 'L', '0', '1'};
constexpr char kJournalEnd[8] = {'S', 'H', 'J', 'R', 'N', 'E', 'N', 'D'};

struct Page {
  std::vector<unsigned char> bytes = std::vector<unsigned char>(kPage, 0);
  std::uint64_t valid = 0;  // bytes of the page that belong to the file
};

struct JournalFile {
  H5FD_t pub;  // must come first: HDF5 sees a JournalFile as an H5FD_t
  int fd = -1;
  bool writable = false;
  std::string path;
  haddr_t eoa = 0, eof = 0;
  std::uint64_t committed = 0;            // bytes [0, committed) may be referenced by the file on disk
  std::map<std::uint64_t, Page> pending;  // page index -> new contents, not yet in the file
  bool failed = false;  // a write failed: what HDF5 flushes next may point at missing data
  int failed_errno = 0;
  bool salvage = false;        // File::open_salvage: the file may be cut short
  std::uint64_t real_eof = 0;  // its size on disk (salvage)
  dev_t dev = 0;
  ino_t ino = 0;
};

std::uint64_t fnv1a(std::uint64_t h, const void* p, std::size_t n) {
  const auto* b = static_cast<const unsigned char*>(p);
  for (std::size_t i = 0; i < n; ++i) {
    h ^= b[i];
    h *= 0x100000001b3ULL;
  }
  return h;
}
constexpr std::uint64_t kFnvSeed = 0xcbf29ce484222325ULL;

herr_t push_errno(const char* func, hid_t minor, const char* what, const std::string& path, int err) {
  H5Epush2(H5E_DEFAULT, __FILE__, func, __LINE__, H5E_ERR_CLS, H5E_VFL, minor,
           "%s: file = '%s', errno = %d, error message = '%s'", what, path.c_str(), err, std::strerror(err));
  return -1;
}

bool write_all(int fd, const void* buf, std::size_t n, std::uint64_t off) {
  const auto* p = static_cast<const unsigned char*>(buf);
  while (n > 0) {
    const ssize_t w = ::pwrite(fd, p, n, static_cast<off_t>(off));
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      if (w == 0) errno = EIO;
      return false;
    }
    p += w;
    n -= static_cast<std::size_t>(w);
    off += static_cast<std::uint64_t>(w);
  }
  return true;
}

// Reads [off, off + n) from the file itself, zeros past its end.
bool read_all(int fd, void* buf, std::size_t n, std::uint64_t off) {
  auto* p = static_cast<unsigned char*>(buf);
  while (n > 0) {
    const ssize_t r = ::pread(fd, p, n, static_cast<off_t>(off));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return false;
    if (r == 0) {
      std::memset(p, 0, n);
      return true;
    }
    p += r;
    n -= static_cast<std::size_t>(r);
    off += static_cast<std::uint64_t>(r);
  }
  return true;
}

std::string journal_path(const std::string& path) { return path + ".journal"; }

void sync_dir_of(const std::string& path) {
  if (fsync_disabled()) return;
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

// The journal's pages if it is complete (magic, records, checksum, end mark), else nothing.
std::optional<std::map<std::uint64_t, Page>> read_journal(const std::string& jpath) {
  std::ifstream in(jpath, std::ios::binary);
  if (!in) return std::nullopt;
  std::vector<char> all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t trailer = 16;
  if (all.size() < 16 + trailer || std::memcmp(all.data(), kJournalMagic, 8) != 0 ||
      std::memcmp(all.data() + all.size() - 8, kJournalEnd, 8) != 0)
    return std::nullopt;
  std::uint64_t stored;
  std::memcpy(&stored, all.data() + all.size() - trailer, 8);
  if (fnv1a(kFnvSeed, all.data(), all.size() - trailer) != stored) return std::nullopt;
  std::map<std::uint64_t, Page> pages;
  std::uint64_t count;
  std::memcpy(&count, all.data() + 8, 8);
  std::size_t pos = 16;
  for (std::uint64_t k = 0; k < count; ++k) {
    std::uint64_t index, valid;
    if (pos + 16 > all.size() - trailer) return std::nullopt;
    std::memcpy(&index, all.data() + pos, 8);
    std::memcpy(&valid, all.data() + pos + 8, 8);
    pos += 16;
    if (valid > kPage || pos + valid > all.size() - trailer) return std::nullopt;
    Page& p = pages[index];
    std::memcpy(p.bytes.data(), all.data() + pos, valid);
    p.valid = valid;
    pos += valid;
  }
  if (pos != all.size() - trailer) return std::nullopt;
  return pages;
}

bool write_pages(int fd, const std::map<std::uint64_t, Page>& pages) {
  for (const auto& [index, page] : pages)
    if (page.valid > 0 && !write_all(fd, page.bytes.data(), page.valid, index * kPage)) return false;
  return true;
}

herr_t jf_close(H5FD_t* f);

// Set by File::open_salvage around its H5Fopen (one thread opens files).
bool g_open_salvage = false;

H5FD_t* jf_open(const char* name, unsigned flags, hid_t, haddr_t maxaddr) {
  if (!name || !*name || maxaddr == 0 || maxaddr == HADDR_UNDEF) {
    H5Epush2(H5E_DEFAULT, __FILE__, "jf_open", __LINE__, H5E_ERR_CLS, H5E_ARGS, H5E_BADVALUE, "invalid file name or address");
    return nullptr;
  }
  int o = (flags & H5F_ACC_RDWR) ? O_RDWR : O_RDONLY;
  if (flags & H5F_ACC_CREAT) o |= O_CREAT;
  if (flags & H5F_ACC_EXCL) o |= O_EXCL;
  const int fd = ::open(name, o | O_CLOEXEC, 0666);
  if (fd < 0) {
    push_errno("jf_open", H5E_CANTOPENFILE, "unable to open file", name, errno);
    return nullptr;
  }
  auto* f = new JournalFile;
  f->fd = fd;
  f->path = name;
  f->writable = (flags & H5F_ACC_RDWR) != 0;
  f->salvage = g_open_salvage;
  // A writer locks the file before it touches anything of it, its journal included: a second
  // writer (a resume started during a running run's flush) must not finish or remove the journal
  // of the flush the first is in the middle of.
  if (f->writable && ::flock(fd, LOCK_EX | LOCK_NB) != 0 && errno != ENOSYS) {
    const int err = errno;
    jf_close(&f->pub);
    H5Epush2(H5E_DEFAULT, __FILE__, "jf_open", __LINE__, H5E_ERR_CLS, H5E_VFL, H5E_CANTLOCKFILE,
             "unable to lock file: file = '%s', errno = %d, error message = '%s'", name, err, std::strerror(err));
    return nullptr;
  }
  if ((flags & H5F_ACC_TRUNC) && ::ftruncate(fd, 0) != 0) {
    const int err = errno;
    jf_close(&f->pub);
    push_errno("jf_open", H5E_CANTOPENFILE, "unable to truncate file", name, err);
    return nullptr;
  }
  const std::string jpath = journal_path(name);
  if (flags & H5F_ACC_TRUNC) {
    ::unlink(jpath.c_str());  // a journal for the old contents must never touch the new file
  } else if (std::optional<std::map<std::uint64_t, Page>> pages = read_journal(jpath)) {
    if (f->writable) {
      // The last flush wrote its journal but was stopped before it finished: finish it now (as a
      // commit: readers opening meanwhile wait).
      CommitLock commit(fd, F_WRLCK, kWriterWait);
      if (!write_pages(fd, *pages) || (!fsync_disabled() && ::fsync(fd) != 0)) {
        const int err = errno;
        jf_close(&f->pub);
        push_errno("jf_open", H5E_WRITEERROR, "unable to apply the flush journal", name, err);
        return nullptr;
      }
      ::unlink(jpath.c_str());
    } else {
      f->pending = std::move(*pages);  // readers see the completed flush without writing
    }
  } else if (f->writable) {
    ::unlink(jpath.c_str());  // an incomplete journal: its flush never touched the file
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    jf_close(&f->pub);
    push_errno("jf_open", H5E_CANTOPENFILE, "unable to stat file", name, err);
    return nullptr;
  }
  f->dev = st.st_dev;
  f->ino = st.st_ino;
  f->eof = static_cast<haddr_t>(st.st_size);
  f->real_eof = f->eof;
  for (const auto& [index, page] : f->pending) f->eof = std::max<haddr_t>(f->eof, index * kPage + page.valid);
  f->committed = f->eof;
  return &f->pub;
}

herr_t jf_close(H5FD_t* pub) {
  auto* f = reinterpret_cast<JournalFile*>(pub);
  const int r = f->fd >= 0 ? ::close(f->fd) : 0;
  const int err = errno;
  const std::string path = f->path;
  delete f;
  return r == 0 ? 0 : push_errno("jf_close", H5E_CANTCLOSEFILE, "unable to close file", path, err);
}

int jf_cmp(const H5FD_t* a, const H5FD_t* b) {
  const auto* x = reinterpret_cast<const JournalFile*>(a);
  const auto* y = reinterpret_cast<const JournalFile*>(b);
  if (x->dev != y->dev) return x->dev < y->dev ? -1 : 1;
  if (x->ino != y->ino) return x->ino < y->ino ? -1 : 1;
  return 0;
}

herr_t jf_query(const H5FD_t*, unsigned long* flags) {
  if (flags)
    *flags = H5FD_FEAT_AGGREGATE_METADATA | H5FD_FEAT_ACCUMULATE_METADATA | H5FD_FEAT_DATA_SIEVE |
             H5FD_FEAT_AGGREGATE_SMALLDATA | H5FD_FEAT_POSIX_COMPAT_HANDLE | H5FD_FEAT_DEFAULT_VFD_COMPATIBLE;
  return 0;
}

haddr_t jf_get_eoa(const H5FD_t* pub, H5FD_mem_t) { return reinterpret_cast<const JournalFile*>(pub)->eoa; }
herr_t jf_set_eoa(H5FD_t* pub, H5FD_mem_t, haddr_t addr) {
  reinterpret_cast<JournalFile*>(pub)->eoa = addr;
  return 0;
}
haddr_t jf_get_eof(const H5FD_t* pub, H5FD_mem_t) {
  const auto* f = reinterpret_cast<const JournalFile*>(pub);
  // A salvaged file claims to reach as far as its metadata says, so that HDF5 opens it; jf_read
  // refuses what lies beyond its real end.
  return f->salvage ? std::max<haddr_t>(f->eof, haddr_t{1} << 62) : f->eof;
}

herr_t jf_get_handle(H5FD_t* pub, hid_t, void** handle) {
  *handle = &reinterpret_cast<JournalFile*>(pub)->fd;
  return 0;
}

herr_t jf_read(H5FD_t* pub, H5FD_mem_t, hid_t, haddr_t addr, size_t size, void* buf) {
  auto* f = reinterpret_cast<JournalFile*>(pub);
  if (f->salvage && addr + size > f->real_eof) {
    H5Epush2(H5E_DEFAULT, __FILE__, "jf_read", __LINE__, H5E_ERR_CLS, H5E_VFL, H5E_TRUNCATED,
             "read past the end of a cut file: addr = %llu, size = %zu, eof = %llu", static_cast<unsigned long long>(addr),
             size, static_cast<unsigned long long>(f->real_eof));
    return -1;
  }
  auto* out = static_cast<unsigned char*>(buf);
  std::uint64_t pos = addr;
  const std::uint64_t end = addr + size;
  for (auto it = f->pending.lower_bound(addr / kPage); it != f->pending.end() && it->first * kPage < end; ++it) {
    const std::uint64_t p0 = it->first * kPage, p1 = p0 + kPage;
    if (p0 > pos && !read_all(f->fd, out + (pos - addr), p0 - pos, pos))
      return push_errno("jf_read", H5E_READERROR, "file read failed", f->path, errno);
    const std::uint64_t from = std::max(pos, p0), to = std::min(end, p1);
    std::memcpy(out + (from - addr), it->second.bytes.data() + (from - p0), to - from);
    pos = to;
  }
  if (pos < end && !read_all(f->fd, out + (pos - addr), end - pos, pos))
    return push_errno("jf_read", H5E_READERROR, "file read failed", f->path, errno);
  return 0;
}

herr_t jf_write(H5FD_t* pub, H5FD_mem_t, hid_t, haddr_t addr, size_t size, const void* buf) {
  auto* f = reinterpret_cast<JournalFile*>(pub);
  const auto* in = static_cast<const unsigned char*>(buf);
  const std::uint64_t end = addr + size;
  // Pages that start below the committed end go to memory; the rest straight to the file.
  const std::uint64_t protected_end = (f->committed + kPage - 1) / kPage * kPage;
  std::uint64_t pos = addr;
  while (pos < end && pos < protected_end) {
    const std::uint64_t index = pos / kPage, p0 = index * kPage;
    auto it = f->pending.find(index);
    if (it == f->pending.end()) {
      Page page;
      page.valid = f->eof > p0 ? std::min<std::uint64_t>(kPage, f->eof - p0) : 0;
      if (page.valid > 0 && !read_all(f->fd, page.bytes.data(), page.valid, p0))
        return push_errno("jf_write", H5E_READERROR, "file read failed", f->path, errno);
      it = f->pending.emplace(index, std::move(page)).first;
    }
    const std::uint64_t to = std::min(end, p0 + kPage);
    std::memcpy(it->second.bytes.data() + (pos - p0), in + (pos - addr), to - pos);
    it->second.valid = std::max(it->second.valid, to - p0);
    pos = to;
  }
  if (pos < end && !write_all(f->fd, in + (pos - addr), end - pos, pos)) {
    f->failed = true;
    f->failed_errno = errno;
    return push_errno("jf_write", H5E_WRITEERROR, "file write failed", f->path, errno);
  }
  f->eof = std::max<haddr_t>(f->eof, end);
  return 0;
}

// Applies the pending pages through the journal (see above).
herr_t jf_flush(H5FD_t* pub, hid_t, hbool_t) {
  auto* f = reinterpret_cast<JournalFile*>(pub);
  if (!f->writable) return 0;
  // After a failed write (disk full) nothing more is committed: the file stays as of its last
  // completed flush, which is what a resume needs.
  if (f->failed)
    return push_errno("jf_flush", H5E_WRITEERROR, "not flushed after an earlier write failed", f->path, f->failed_errno);
  const bool sync = !fsync_disabled();
  if (!f->pending.empty()) {
    if (sync && ::fsync(f->fd) != 0) return push_errno("jf_flush", H5E_WRITEERROR, "unable to sync file", f->path, errno);
    // From the journal's creation to its removal, bytes a reader may rely on change: readers
    // opening now wait (CommitLock), and those already open re-read under it.
    CommitLock commit(f->fd, F_WRLCK, kWriterWait);
    const std::string jpath = journal_path(f->path);
    std::vector<unsigned char> j(kJournalMagic, kJournalMagic + 8);
    const auto put = [&j](const void* p, std::size_t n) {
      j.insert(j.end(), static_cast<const unsigned char*>(p), static_cast<const unsigned char*>(p) + n);
    };
    const std::uint64_t count = f->pending.size();
    put(&count, 8);
    for (const auto& [index, page] : f->pending) {
      put(&index, 8);
      put(&page.valid, 8);
      put(page.bytes.data(), page.valid);
    }
    const std::uint64_t sum = fnv1a(kFnvSeed, j.data(), j.size());
    put(&sum, 8);
    put(kJournalEnd, 8);
    const int jfd = ::open(jpath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0666);
    if (jfd < 0) return f->failed = true, f->failed_errno = errno, push_errno("jf_flush", H5E_WRITEERROR, "unable to create the flush journal", jpath, errno);
    if (!write_all(jfd, j.data(), j.size(), 0) || (sync && ::fsync(jfd) != 0)) {
      const int err = errno;
      ::close(jfd);
      ::unlink(jpath.c_str());  // incomplete: the file itself is still as of its last flush
      f->failed = true;
      f->failed_errno = err;
      return push_errno("jf_flush", H5E_WRITEERROR, "unable to write the flush journal", jpath, err);
    }
    ::close(jfd);
    sync_dir_of(f->path);
    if (!write_pages(f->fd, f->pending) || (sync && ::fsync(f->fd) != 0)) {
      f->failed = true;  // the complete journal stays: the next open finishes this flush
      f->failed_errno = errno;
      return push_errno("jf_flush", H5E_WRITEERROR, "file write failed", f->path, f->failed_errno);
    }
    ::unlink(jpath.c_str());
    f->pending.clear();
  } else if (sync && ::fsync(f->fd) != 0) {
    return push_errno("jf_flush", H5E_WRITEERROR, "unable to sync file", f->path, errno);
  }
  f->committed = f->eoa;
  return 0;
}

// Sets the file's size to its end of allocation, but never cuts committed bytes.
herr_t jf_truncate(H5FD_t* pub, hid_t, hbool_t) {
  auto* f = reinterpret_cast<JournalFile*>(pub);
  if (!f->writable || f->failed) return 0;
  const std::uint64_t size = std::max<std::uint64_t>(f->eoa, f->committed);
  if (size != f->eof) {
    if (::ftruncate(f->fd, static_cast<off_t>(size)) != 0) {
      f->failed = true;
      f->failed_errno = errno;
      return push_errno("jf_truncate", H5E_SEEKERROR, "unable to extend or truncate file", f->path, errno);
    }
    f->eof = size;
  }
  return 0;
}

herr_t jf_lock(H5FD_t* pub, hbool_t rw) {
  auto* f = reinterpret_cast<JournalFile*>(pub);
  if (::flock(f->fd, (rw ? LOCK_EX : LOCK_SH) | LOCK_NB) != 0) {
    if (errno == ENOSYS) return 0;
    return push_errno("jf_lock", H5E_CANTLOCKFILE, "unable to lock file", f->path, errno);
  }
  return 0;
}
herr_t jf_unlock(H5FD_t* pub) {
  auto* f = reinterpret_cast<JournalFile*>(pub);
  if (::flock(f->fd, LOCK_UN) != 0 && errno != ENOSYS)
    return push_errno("jf_unlock", H5E_CANTUNLOCKFILE, "unable to unlock file", f->path, errno);
  return 0;
}

const H5FD_class_t kJournalClass = {
    "shearcell_journal",                                        // name
    static_cast<haddr_t>((std::uint64_t{1} << 63) - 1),         // maxaddr
    H5F_CLOSE_WEAK,                                             // fc_degree
    nullptr, nullptr, nullptr, nullptr,                         // terminate, sb_size, sb_encode, sb_decode
    0, nullptr, nullptr, nullptr,                               // fapl_size, fapl_get, fapl_copy, fapl_free
    0, nullptr, nullptr,                                        // dxpl_size, dxpl_copy, dxpl_free
    jf_open, jf_close, jf_cmp, jf_query,
    nullptr,                                                    // get_type_map
    nullptr, nullptr,                                           // alloc, free
    jf_get_eoa, jf_set_eoa, jf_get_eof, jf_get_handle,
    jf_read, jf_write, jf_flush, jf_truncate, jf_lock, jf_unlock,
    H5FD_FLMAP_DICHOTOMY,
};

hid_t journal_driver() {
  static const hid_t id = H5FDregister(&kJournalClass);
  return id;
}

}  // namespace

namespace {

// Writable files keep their metadata in memory until flush() (no cache evictions) and never
// reuse freed file space, so between flushes the bytes on disk that the last flushed metadata
// points to are left alone: a writer killed at any moment leaves the file as it was at its last
// flush, plus unreferenced bytes at the end.
Id writable_fapl() {
  Id fapl(H5Pcreate(H5P_FILE_ACCESS));
  H5Pset_driver(fapl.get(), journal_driver(), nullptr);
  H5AC_cache_config_t mdc{};
  mdc.version = H5AC__CURR_CACHE_CONFIG_VERSION;
  if (H5Pget_mdc_config(fapl.get(), &mdc) >= 0) {
    mdc.evictions_enabled = false;
    mdc.incr_mode = H5C_incr__off;
    mdc.flash_incr_mode = H5C_flash_incr__off;
    mdc.decr_mode = H5C_decr__off;
    H5Pset_mdc_config(fapl.get(), &mdc);
  }
  return fapl;
}

void check_openable(const std::string& name, const std::filesystem::path& path) {
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (ec && ec != std::errc::no_such_file_or_directory) fail_file(name, "cannot open (" + ec.message() + ")");
  if (!std::filesystem::exists(st)) fail_file(name, "cannot open (no such file)");
  if (std::filesystem::is_directory(st)) fail_file(name, "cannot open (is a directory)");
  if (::access(path.c_str(), R_OK) != 0) fail_file(name, std::string("cannot open (") + std::strerror(errno) + ")");
  const htri_t is_hdf5 = H5Fis_hdf5(path.c_str());
  if (is_hdf5 == 0) fail_file(name, "not an HDF5 file");
  if (is_hdf5 < 0) {
    const Failure f = last_failure();
    fail_file(name, "cannot open" + hint_for(f, nullptr));
  }
}

}  // namespace

namespace {

// An open file description's lock on one byte far past any data (Linux OFD locks: released when
// the description is closed, whichever process or thread holds it, and independent of the flock
// that keeps writers apart).
constexpr off_t kCommitLockByte = off_t{1} << 62;

CommitLock::CommitLock(int fd, short type, double max_wait) : fd_(fd) { acquire(type, max_wait); }

CommitLock::CommitLock(const std::string& path, short type, double max_wait)
    : fd_(::open(path.c_str(), O_RDONLY | O_CLOEXEC)), own_fd_(true) {
  if (fd_ >= 0) acquire(type, max_wait);
}

void CommitLock::acquire(short type, double max_wait) {
  struct flock lk {};
  lk.l_type = type;
  lk.l_whence = SEEK_SET;
  lk.l_start = kCommitLockByte;
  lk.l_len = 1;
  // Poll rather than block: after max_wait (a stopped process holding the lock) go on without it.
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0;; ++k) {
    if (::fcntl(fd_, F_OFD_SETLK, &lk) == 0) {
      held_ = true;
      return;
    }
    if (errno != EAGAIN && errno != EACCES && errno != EINTR) return;  // no OFD locks here (ENOLCK, EINVAL)
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > max_wait) return;
    std::this_thread::sleep_for(std::chrono::microseconds(k < 100 ? 100 : 2000));
  }
}

CommitLock::~CommitLock() {
  if (held_) {
    struct flock lk {};
    lk.l_type = F_UNLCK;
    lk.l_whence = SEEK_SET;
    lk.l_start = kCommitLockByte;
    lk.l_len = 1;
    ::fcntl(fd_, F_OFD_SETLK, &lk);
  }
  if (own_fd_ && fd_ >= 0) ::close(fd_);
}

// Loads every object header, attribute and chunk index of an open file into its metadata cache
// (which, with evictions off, keeps them): afterwards the reader never reads metadata the file's
// writer may rewrite in place at its next commit, so what it sees is one flush's state.
herr_t preload_object(hid_t group, const char* name, const H5L_info_t* info, void*) {
  if (info->type != H5L_TYPE_HARD) return 0;
  Id obj(H5Oopen(group, name, H5P_DEFAULT));
  if (!obj.valid()) return -1;
  const int nattr = H5Aget_num_attrs(obj.get());
  for (int k = 0; k < nattr; ++k) {
    Id a(H5Aopen_by_idx(obj.get(), ".", H5_INDEX_NAME, H5_ITER_INC, static_cast<hsize_t>(k), H5P_DEFAULT, H5P_DEFAULT));
    if (!a.valid()) return -1;
  }
  if (H5Iget_type(obj.get()) == H5I_DATASET) {
    Id dcpl(H5Dget_create_plist(obj.get()));
    if (dcpl.valid() && H5Pget_layout(dcpl.get()) == H5D_CHUNKED) {
      Id space(H5Dget_space(obj.get()));
      hsize_t chunks = 0;  // counting them walks, and so loads, the whole chunk index
      if (!space.valid() || H5Dget_num_chunks(obj.get(), space.get(), &chunks) < 0) return -1;
    }
  }
  return 0;
}

bool preload(hid_t file) {
  Id root(H5Oopen(file, "/", H5P_DEFAULT));
  if (!root.valid()) return false;
  const int nattr = H5Aget_num_attrs(root.get());
  for (int k = 0; k < nattr; ++k) {
    Id a(H5Aopen_by_idx(root.get(), ".", H5_INDEX_NAME, H5_ITER_INC, static_cast<hsize_t>(k), H5P_DEFAULT, H5P_DEFAULT));
    if (!a.valid()) return false;
  }
  return H5Lvisit(file, H5_INDEX_NAME, H5_ITER_INC, preload_object, nullptr) >= 0;
}

// Readers keep all the metadata they load (see preload).
Id reader_fapl() {
  Id fapl(H5Pcreate(H5P_FILE_ACCESS));
  H5Pset_driver(fapl.get(), journal_driver(), nullptr);  // reads through a completed flush journal
  // Readers take no file lock: a run is read while its writer holds it.
  H5Pset_file_locking(fapl.get(), false, true);
  H5AC_cache_config_t mdc{};
  mdc.version = H5AC__CURR_CACHE_CONFIG_VERSION;
  if (H5Pget_mdc_config(fapl.get(), &mdc) >= 0) {
    mdc.evictions_enabled = false;
    mdc.incr_mode = H5C_incr__off;
    mdc.flash_incr_mode = H5C_flash_incr__off;
    mdc.decr_mode = H5C_decr__off;
    H5Pset_mdc_config(fapl.get(), &mdc);
  }
  return fapl;
}

}  // namespace

File::File(std::shared_ptr<const Object::FileRef> ref, Id id, bool writable)
    : ref_(std::move(ref)), id_(std::move(id)), writable_(writable) {
  Id g(H5Gopen2(id_.get(), "/", H5P_DEFAULT));
  if (!g.valid()) fail_file(ref_->name, "cannot open the root group" + hint_for(last_failure(), "file corrupted?"));
  root_.reset(new Group(ref_, "/", std::move(g), "group"));
}

File File::create(const std::filesystem::path& path) {
  silence_hdf5();
  auto ref = std::make_shared<const Object::FileRef>(Object::FileRef{path.string()});
  Id fcpl(H5Pcreate(H5P_FILE_CREATE));
  H5Pset_file_space_strategy(fcpl.get(), H5F_FSPACE_STRATEGY_NONE, false, 1);
  Id fapl = writable_fapl();
  Id f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl.get(), fapl.get()));
  if (!f.valid()) fail_file(ref->name, "cannot create" + hint_for(last_failure(), nullptr));
  return File(ref, std::move(f), true);
}

File File::open_read(const std::filesystem::path& path) {
  silence_hdf5();
  auto ref = std::make_shared<const Object::FileRef>(Object::FileRef{path.string(), true});
  // No commit of a writer while the file is opened and its metadata loaded: the reader then holds
  // one flush's state (preload) and its writer goes on appending behind it.
  CommitLock opening(path.string(), F_RDLCK, kReaderWait);
  check_openable(ref->name, path);
  Id fapl = reader_fapl();
  Id f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl.get()));
  if (!f.valid()) fail_file(ref->name, "cannot open" + hint_for(last_failure(), "file truncated or corrupted?"));
  if (!preload(f.get()))
    fail_file(ref->name, "cannot read its structure" + hint_for(last_failure(), "file truncated or corrupted?"));
  return File(ref, std::move(f), false);
}

File File::open_salvage(const std::filesystem::path& path) {
  silence_hdf5();
  auto ref = std::make_shared<const Object::FileRef>(Object::FileRef{path.string(), true});
  check_openable(ref->name, path);
  Id fapl = reader_fapl();
  g_open_salvage = true;
  Id f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl.get()));
  g_open_salvage = false;
  if (!f.valid()) fail_file(ref->name, "cannot open" + hint_for(last_failure(), "file corrupted?"));
  return File(ref, std::move(f), false);
}

File File::open_write(const std::filesystem::path& path) {
  silence_hdf5();
  auto ref = std::make_shared<const Object::FileRef>(Object::FileRef{path.string()});
  check_openable(ref->name, path);
  Id fapl = writable_fapl();
  Id f(H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl.get()));
  if (!f.valid()) {
    const Failure fl = last_failure();
    if (access(path.c_str(), W_OK) != 0)
      fail_file(ref->name, std::string("cannot open for writing (") + std::strerror(errno) + ")");
    fail_file(ref->name, "cannot open for writing" + hint_for(fl, "file truncated or corrupted?"));
  }
  return File(ref, std::move(f), true);
}

Group File::group(const std::string& path) const {
  const std::string abs = path.starts_with('/') ? path : "/" + path;
  if (abs == "/") {
    Id g(H5Gopen2(id_.get(), "/", H5P_DEFAULT));
    return Group(ref_, "/", std::move(g), "group");
  }
  if (!exists(abs)) fail_file(ref_->name, "group " + abs + " is missing");
  Id g(H5Gopen2(id_.get(), abs.c_str(), H5P_DEFAULT));
  if (!g.valid())
    fail_file(ref_->name, "group " + abs + ": cannot open" +
                              hint_for(last_failure(), "not a group, or file truncated or corrupted?"));
  return Group(ref_, abs, std::move(g), "group");
}

Dataset File::dataset(const std::string& path) const {
  const std::string abs = path.starts_with('/') ? path : "/" + path;
  if (!exists(abs)) fail_file(ref_->name, "dataset " + abs + " is missing");
  Id ds(H5Dopen2(id_.get(), abs.c_str(), H5P_DEFAULT));
  if (!ds.valid())
    fail_file(ref_->name, "dataset " + abs + ": cannot open" +
                              hint_for(last_failure(), "not a dataset, or file truncated or corrupted?"));
  return Dataset(ref_, abs, std::move(ds));
}

bool File::exists(const std::string& path) const {
  // H5Lexists needs every intermediate link to exist, so walk the path one component at a time.
  std::string prefix;
  std::size_t pos = path.starts_with('/') ? 1 : 0;
  while (pos <= path.size()) {
    const std::size_t next = std::min(path.find('/', pos), path.size());
    if (next > pos) {
      prefix += '/';
      prefix.append(path, pos, next - pos);
      const htri_t r = H5Lexists(id_.get(), prefix.c_str(), H5P_DEFAULT);
      if (r < 0)
        fail_file(ref_->name, "cannot look up " + prefix + hint_for(last_failure(), "file truncated or corrupted?"));
      if (r == 0) return false;
      if (next < path.size()) {
        H5O_info_t info;
        if (H5Oget_info_by_name(id_.get(), prefix.c_str(), &info, H5P_DEFAULT) < 0 || info.type != H5O_TYPE_GROUP) {
          H5Eclear2(H5E_DEFAULT);
          return false;
        }
      }
    }
    pos = next + 1;
  }
  return true;
}

void File::flush() {
  if (id_.valid() && H5Fflush(id_.get(), H5F_SCOPE_GLOBAL) < 0)
    fail_file(ref_->name, "cannot flush" + hint_for(last_failure(), "disk full?"));
}

// SHEARCELL_NO_FSYNC=1 (tests, scratch runs) skips every fsync: files still survive a killed
// process (the kernel holds the pages), only a machine crash could lose the newest ones.
bool fsync_disabled() {
  static const bool skip = [] {
    const char* v = std::getenv("SHEARCELL_NO_FSYNC");
    return v != nullptr && *v != '\0' && *v != '0';
  }();
  return skip;
}

void File::flush_and_sync() {
  flush();
  // fsync through the open file's own descriptor: the file may have been renamed since opening.
  void* handle = nullptr;
  if (H5Fget_vfd_handle(id_.get(), H5P_DEFAULT, &handle) >= 0 && handle != nullptr) {
    if (fsync_disabled()) return;
    if (::fsync(*static_cast<int*>(handle)) != 0)
      fail_file(ref_->name, std::string("cannot sync to disk (") + std::strerror(errno) + ")");
    return;
  }
  sync_path(ref_->name);
}

void File::close() {
  root_.reset();
  if (id_.valid()) {
    const hid_t id = id_.get();
    // Close through the Id so a failure still leaves no dangling identifier.
    const herr_t r = H5Fflush(id, H5F_SCOPE_GLOBAL);
    id_.reset();
    if (r < 0) fail_file(ref_->name, "cannot write on close" + hint_for(last_failure(), "disk full?"));
  }
}

JournalState journal_state(const std::filesystem::path& file) {
  const std::string jpath = journal_path(file.string());
  std::error_code ec;
  if (!std::filesystem::exists(jpath, ec)) return JournalState::none;
  return read_journal(jpath) ? JournalState::complete : JournalState::incomplete;
}

void sync_path(const std::filesystem::path& path) {
  if (fsync_disabled()) return;
  const bool dir = std::filesystem::is_directory(path);
  const int fd = ::open(path.c_str(), dir ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0) throw FileError(path.string() + ": cannot open to sync (" + std::strerror(errno) + ")");
  const int r = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (r != 0) throw FileError(path.string() + ": cannot sync to disk (" + std::strerror(err) + ")");
}

}  // namespace shearcell::h5
