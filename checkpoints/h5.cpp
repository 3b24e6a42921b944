// The HDF5 wrapper (h5.hpp): identifiers, objects, attributes, datasets, files; every failure a
// one-line FileError. The file driver under it is journal_driver.cpp.
#include "checkpoints/h5.hpp"

#include <fcntl.h>
#include <hdf5_hl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <numeric>
#include <system_error>
#include <type_traits>

#include "checkpoints/journal_driver.hpp"
#include "core/error.hpp"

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
  } else if (cls == H5T_ENUM) {
    Id base(H5Tget_super(type.get()));
    if (!base.valid() || H5Tget_size(base.get()) != 1 || H5Tget_sign(base.get()) != H5T_SGN_NONE)
      fail("unsupported element type (an enumeration not of unsigned bytes)");
    type_ = Type::u8;
    enum_memory_type_ = Id(H5Tget_native_type(type.get(), H5T_DIR_ASCEND));
    if (!enum_memory_type_.valid()) fail("cannot read its enumeration type" + hint_for(last_failure(), nullptr));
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

template <class T> hid_t Dataset::memory_type() const {
  if constexpr (std::is_same_v<T, std::uint8_t>)
    if (enum_memory_type_.valid()) return enum_memory_type_.get();
  if (enum_memory_type_.valid()) fail(std::string("cannot write an enumeration from ") + type_name(type_of<T>()));
  return native_type(type_of<T>());
}

std::vector<std::string> Dataset::enum_labels() const {
  std::vector<std::string> out;
  if (!enum_memory_type_.valid()) return out;
  const int n = H5Tget_nmembers(enum_memory_type_.get());
  for (int k = 0; k < n; ++k) {
    std::uint8_t v = 0;
    H5Tget_member_value(enum_memory_type_.get(), static_cast<unsigned>(k), &v);
    char* name = H5Tget_member_name(enum_memory_type_.get(), static_cast<unsigned>(k));
    if (out.size() <= v) out.resize(v + 1u);
    if (name) out[v] = name;
    H5free_memory(name);
  }
  return out;
}

void Dataset::make_scale(const std::string& name) {
  if (H5DSset_scale(id(), name.c_str()) < 0) fail("cannot make it a dimension scale" + hint_for(last_failure(), nullptr));
}

void Dataset::attach_scale(const Dataset& scale, unsigned dim) {
  if (H5DSattach_scale(id(), scale.id(), dim) < 0)
    fail("cannot attach the dimension scale " + scale.path() + hint_for(last_failure(), nullptr));
}

std::string Dataset::attached_scale(unsigned dim) const {
  std::string found;
  if (H5DSget_num_scales(id(), dim) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    return found;
  }
  H5DSiterate_scales(
      id(), dim, nullptr,
      [](hid_t, unsigned, hid_t scale, void* out) -> herr_t {
        const ssize_t n = H5Iget_name(scale, nullptr, 0);
        if (n > 0) {
          std::string name(static_cast<std::size_t>(n), '\0');
          H5Iget_name(scale, name.data(), static_cast<std::size_t>(n) + 1);
          *static_cast<std::string*>(out) = name;
        }
        return 1;
      },
      &found);
  return found;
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
      H5Dwrite(id(), memory_type<T>(), s.mem_space.get(), s.file_space.get(), H5P_DEFAULT, values.data()) < 0)
    fail("cannot write" + hint_for(last_failure(), nullptr));
}

namespace {

// Reads rows [i0, i1) of `dataset` into `out`; the failure (if any) is left in `failure`.
template <class T>
bool read_rows(hid_t dataset, hid_t mem_type, const std::vector<hsize_t>& row_dims, std::uint64_t i0, std::uint64_t i1,
               T* out, Failure& failure) {
  Id space(H5Dget_space(dataset));
  const bool scalar = space.valid() && H5Sget_simple_extent_ndims(space.get()) == 0;
  // The selection lives until the failure is read: closing an identifier clears HDF5's error stack.
  Selection s;
  herr_t r;
  if (scalar) {
    r = H5Dread(dataset, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out);
  } else {
    s = select_rows(dataset, row_dims, i0, i1 - i0);
    r = s.mem_space.valid()
            ? H5Dread(dataset, mem_type, s.mem_space.get(), s.file_space.get(), H5P_DEFAULT, out)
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
  if constexpr (!std::is_same_v<T, std::uint8_t>) {
    // An enumeration read as numbers (a generic reader, e.g. the CSV export): its values.
    if (enum_memory_type_.valid()) {
      std::vector<std::uint8_t> values((i1 - i0) * row_size_);
      read_into(i0, i1, values.data());
      std::copy(values.begin(), values.end(), out);
      return;
    }
  }
  Failure failure;
  if (read_rows(id(), memory_type<T>(), row_dims_, i0, i1, out, failure)) return;
  if (file_->read_only) {
    // A writer may have been committing a flush into the rewritten last chunk of a column just
    // then: read again once no commit is under way (the chunk is whole again, its first rows
    // unchanged) before calling the data damaged.
    journal::CommitLock wait(file_->name, F_RDLCK, journal::kReaderWait);
    if (read_rows(id(), memory_type<T>(), row_dims_, i0, i1, out, failure)) return;
  }
  if (failure.checksum) {
    // Name the first chunk that fails, not the whole request.
    const std::uint64_t step = std::max<std::uint64_t>(chunk_rows(), 1);
    std::vector<T> probe;
    for (std::uint64_t c0 = i0 / step * step; c0 < i1; c0 += step) {
      const std::uint64_t a = std::max(c0, i0), b = std::min(c0 + step, i1);
      probe.resize((b - a) * row_size_);
      Failure f;
      if (read_rows(id(), memory_type<T>(), row_dims_, a, b, probe.data(), f) || !f.checksum) continue;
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
  Id enum_type;
  if (ok && !options.enum_labels.empty()) {
    if (t != Type::u8) throw FileError(file_->name + ": dataset " + child_path(name) + ": an enumeration must be u8");
    enum_type = Id(H5Tenum_create(H5T_STD_U8LE));
    for (std::size_t k = 0; ok && k < options.enum_labels.size(); ++k) {
      const std::uint8_t v = static_cast<std::uint8_t>(k);
      ok = enum_type.valid() && H5Tenum_insert(enum_type.get(), options.enum_labels[k].c_str(), &v) >= 0;
    }
  }
  Id ds(ok ? H5Dcreate2(id(), name.c_str(), enum_type.valid() ? enum_type.get() : file_type(t), space.get(),
                        H5P_DEFAULT, dcpl.get(), H5P_DEFAULT)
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


namespace {

// Writable files keep their metadata in memory until flush() (no cache evictions) and never
// reuse freed file space, so between flushes the bytes on disk that the last flushed metadata
// points to are left alone: a writer killed at any moment leaves the file as it was at its last
// flush, plus unreferenced bytes at the end.
// The journaling driver, with a metadata cache that keeps everything it loads.
Id journal_fapl() {
  Id fapl(H5Pcreate(H5P_FILE_ACCESS));
  H5Pset_driver(fapl.get(), journal::driver(), nullptr);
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

Id writable_fapl() { return journal_fapl(); }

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
  Id fapl = journal_fapl();  // reads through a completed flush journal
  // Readers take no file lock: a run is read while its writer holds it.
  H5Pset_file_locking(fapl.get(), false, true);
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
  journal::CommitLock opening(path.string(), F_RDLCK, journal::kReaderWait);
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
  Id f;
  {
    const journal::SalvageOpen salvage;
    f = Id(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl.get()));
  }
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
  const std::string jpath = journal::journal_path(file.string());
  std::error_code ec;
  if (!std::filesystem::exists(jpath, ec)) return JournalState::none;
  return journal::journal_complete(jpath) ? JournalState::complete : JournalState::incomplete;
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
