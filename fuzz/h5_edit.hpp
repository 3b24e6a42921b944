#pragma once
// Structure-aware mutation of HDF5 files for the reader fuzz targets. Random bytes make libhdf5
// reject (or trip over) a file long before our readers see it; these edits instead keep the file
// valid HDF5 and change what our readers rely on: a dataset replaced by one of another type, rank
// or (possibly huge, unallocated) shape, deleted, resized or overwritten with arbitrary values; an
// attribute retyped, given another value or deleted; a group turned into a dataset or vice versa.
#include <fuzzer/FuzzedDataProvider.h>
#include <hdf5.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace shearcell::fuzz {

struct H5Object {
  std::string path;
  bool dataset = false;
  std::vector<std::string> attrs;
};

namespace detail {
inline herr_t collect_attr(hid_t, const char* name, const H5A_info_t*, void* out) {
  static_cast<std::vector<std::string>*>(out)->emplace_back(name);
  return 0;
}
inline herr_t collect_object(hid_t root, const char* name, const H5O_info_t* info, void* out) {
  auto& objects = *static_cast<std::vector<H5Object>*>(out);
  H5Object o;
  o.path = std::string(name) == "." ? "/" : "/" + std::string(name);
  o.dataset = info->type == H5O_TYPE_DATASET;
  hid_t obj = H5Oopen(root, name, H5P_DEFAULT);
  if (obj >= 0) {
    hsize_t idx = 0;
    H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_INC, &idx, collect_attr, &o.attrs);
    H5Oclose(obj);
  }
  objects.push_back(std::move(o));
  return 0;
}
}  // namespace detail

// Every group and dataset of a file, with its attribute names.
inline std::vector<H5Object> list_objects(const std::filesystem::path& path) {
  std::vector<H5Object> objects;
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return objects;
  H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_INC, detail::collect_object, &objects, H5O_INFO_BASIC);
  H5Fclose(f);
  return objects;
}

inline hsize_t pick_extent(FuzzedDataProvider& in) {
  static constexpr std::array<hsize_t, 16> extents{0, 1, 2, 3, 4, 5, 7, 12, 64, 1000, hsize_t{1} << 20,
                                                   hsize_t{1} << 31, (hsize_t{1} << 32) + 1, hsize_t{1} << 40,
                                                   hsize_t{1} << 62, ~hsize_t{0} >> 1};
  return in.PickValueInArray(extents);
}

inline hid_t pick_type(FuzzedDataProvider& in, bool& is_string) {
  is_string = false;
  switch (in.ConsumeIntegralInRange(0, 7)) {
    case 0: return H5Tcopy(H5T_IEEE_F64LE);
    case 1: return H5Tcopy(H5T_STD_I32LE);
    case 2: return H5Tcopy(H5T_STD_U8LE);
    case 3: return H5Tcopy(H5T_STD_I64LE);
    case 4: return H5Tcopy(H5T_STD_U64LE);
    case 5: return H5Tcopy(H5T_IEEE_F32BE);
    case 6: return H5Tcopy(H5T_STD_I16BE);
    default: {
      is_string = true;
      hid_t t = H5Tcopy(H5T_C_S1);
      H5Tset_size(t, in.ConsumeIntegralInRange<std::size_t>(1, 16));
      return t;
    }
  }
}

// Bytes for n elements of the given size: from the input while it lasts, then zeros.
inline std::vector<std::uint8_t> consume_payload(FuzzedDataProvider& in, std::size_t bytes) {
  std::vector<std::uint8_t> v = in.ConsumeBytes<std::uint8_t>(bytes);
  v.resize(bytes, 0);
  return v;
}

inline void replace_with_dataset(hid_t file, const std::string& path, FuzzedDataProvider& in) {
  H5Ldelete(file, path.c_str(), H5P_DEFAULT);
  bool is_string = false;
  hid_t type = pick_type(in, is_string);
  const int rank = in.ConsumeIntegralInRange(0, 3);
  std::vector<hsize_t> dims(rank);
  for (auto& d : dims) d = pick_extent(in);
  long double total = 1;
  for (hsize_t d : dims) total *= static_cast<long double>(d);
  const std::size_t elem = H5Tget_size(type);
  hid_t space = H5Screate_simple(rank, dims.data(), nullptr);
  if (rank == 0) {
    H5Sclose(space);
    space = H5Screate(H5S_SCALAR);
  }
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  const bool small = total <= 4096;
  if (!small) {
    // Unallocated chunks: a huge shape costs nothing on disk, which is exactly the hostile case.
    std::vector<hsize_t> chunk(rank);
    for (int i = 0; i < rank; ++i) chunk[i] = std::clamp<hsize_t>(dims[i], 1, 16);
    H5Pset_chunk(dcpl, rank, chunk.data());
  }
  hid_t ds = H5Dcreate2(file, path.c_str(), type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  if (ds >= 0 && small && total > 0) {
    const std::vector<std::uint8_t> bytes = consume_payload(in, static_cast<std::size_t>(total) * elem);
    H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data());
  }
  if (ds >= 0) H5Dclose(ds);
  H5Pclose(dcpl);
  H5Sclose(space);
  H5Tclose(type);
}

inline void overwrite_values(hid_t file, const std::string& path, FuzzedDataProvider& in) {
  hid_t ds = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
  if (ds < 0) return;
  hid_t space = H5Dget_space(ds);
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  if (n > 0 && n <= 65536) {
    // Doubles, converted by HDF5 to the stored type: NaN, infinities, unsorted times, ids out of range.
    std::vector<double> v(static_cast<std::size_t>(n));
    for (auto& x : v) {
      switch (in.ConsumeIntegralInRange(0, 3)) {
        case 0: x = in.ConsumeFloatingPoint<double>(); break;
        case 1: x = in.ConsumeIntegralInRange<int>(-3, 300); break;
        case 2: x = std::numeric_limits<double>::quiet_NaN(); break;
        default: x = in.ConsumeProbability<double>(); break;
      }
    }
    H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  }
  H5Sclose(space);
  H5Dclose(ds);
}

inline void resize(hid_t file, const std::string& path, FuzzedDataProvider& in) {
  hid_t ds = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
  if (ds < 0) return;
  hid_t space = H5Dget_space(ds);
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank > 0) {
    std::vector<hsize_t> dims(rank);
    H5Sget_simple_extent_dims(space, dims.data(), nullptr);
    const hsize_t was = dims[0];
    dims[0] = pick_extent(in);
    // Shrinking visits every chunk of the rows cut: from a huge extent (an earlier edit) libhdf5
    // would take for ever, so that edit does not happen.
    if (dims[0] >= was || was <= (hsize_t{1} << 20)) H5Dset_extent(ds, dims.data());
  }
  H5Sclose(space);
  H5Dclose(ds);
}

inline void edit_attribute(hid_t file, const H5Object& o, FuzzedDataProvider& in) {
  static const std::array<const char*, 8> common{"format_version", "kind", "checksum", "t", "config",
                                                 "box", "n_particles", "walls_logged"};
  const std::string name = !o.attrs.empty() && in.ConsumeBool()
                               ? o.attrs[in.ConsumeIntegralInRange<std::size_t>(0, o.attrs.size() - 1)]
                               : std::string(in.PickValueInArray(common));
  hid_t obj = H5Oopen(file, o.path.c_str(), H5P_DEFAULT);
  if (obj < 0) return;
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  const int kind = in.ConsumeIntegralInRange(0, 7);
  hid_t type = -1, space = -1, mem = -1;
  std::vector<std::uint8_t> value;
  std::string text;
  const char* text_ptr = nullptr;
  const void* data = nullptr;
  double d = 0;
  std::int64_t i = 0;
  std::vector<double> array;
  switch (kind) {
    case 0:  // delete only
      break;
    case 1:
      i = in.ConsumeIntegral<std::int32_t>();
      type = H5Tcopy(H5T_STD_I32LE), mem = H5Tcopy(H5T_NATIVE_INT64), data = &i;
      break;
    case 2:
      i = in.ConsumeIntegral<std::int64_t>();
      type = H5Tcopy(H5T_STD_U64LE), mem = H5Tcopy(H5T_NATIVE_INT64), data = &i;
      break;
    case 3:
      d = in.ConsumeBool() ? std::numeric_limits<double>::quiet_NaN() : in.ConsumeFloatingPoint<double>();
      type = H5Tcopy(H5T_IEEE_F64LE), mem = H5Tcopy(H5T_NATIVE_DOUBLE), data = &d;
      break;
    case 4:
      text = in.ConsumeRandomLengthString(256);
      type = H5Tcopy(H5T_C_S1);
      H5Tset_size(type, H5T_VARIABLE);
      mem = H5Tcopy(type);
      text_ptr = text.c_str();
      data = &text_ptr;
      break;
    case 5:
      text = in.ConsumeRandomLengthString(64);
      type = H5Tcopy(H5T_C_S1);
      H5Tset_size(type, std::max<std::size_t>(1, text.size()));
      mem = H5Tcopy(type);
      text.resize(std::max<std::size_t>(1, text.size()), '\0');
      data = text.data();
      break;
    case 6: {
      array.resize(in.ConsumeIntegralInRange<std::size_t>(0, 5));
      for (auto& x : array) x = in.ConsumeFloatingPoint<double>();
      type = H5Tcopy(H5T_IEEE_F64LE), mem = H5Tcopy(H5T_NATIVE_DOUBLE), data = array.data();
      const hsize_t n = array.size();
      space = n ? H5Screate_simple(1, &n, nullptr) : H5Screate(H5S_NULL);
      break;
    }
    default: {  // an integer array where a scalar is expected
      array.assign(in.ConsumeIntegralInRange<std::size_t>(2, 4), 1.0);
      type = H5Tcopy(H5T_STD_I32LE), mem = H5Tcopy(H5T_NATIVE_DOUBLE), data = array.data();
      const hsize_t n = array.size();
      space = H5Screate_simple(1, &n, nullptr);
      break;
    }
  }
  if (type >= 0) {
    if (space < 0) space = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
    if (a >= 0) {
      if (data && !(kind == 6 && array.empty())) H5Awrite(a, mem, data);
      H5Aclose(a);
    }
    H5Sclose(space);
    H5Tclose(type);
    H5Tclose(mem);
  }
  H5Oclose(obj);
}

// Applies 1..8 edits chosen by the input to the HDF5 file at `path` (a copy of a valid file whose
// objects are `objects`). HDF5 failures are ignored: the edit simply does not happen.
inline void apply_edits(const std::filesystem::path& path, const std::vector<H5Object>& objects,
                        FuzzedDataProvider& in) {
  if (objects.empty()) return;
  hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  if (file < 0) return;
  const int edits = in.ConsumeIntegralInRange(1, 8);
  for (int e = 0; e < edits && in.remaining_bytes() > 0; ++e) {
    const H5Object& o = objects[in.ConsumeIntegralInRange<std::size_t>(0, objects.size() - 1)];
    switch (in.ConsumeIntegralInRange(0, 5)) {
      case 0: if (o.path != "/") replace_with_dataset(file, o.path, in); break;
      case 1: if (o.path != "/") H5Ldelete(file, o.path.c_str(), H5P_DEFAULT); break;
      case 2: edit_attribute(file, o, in); break;
      case 3: resize(file, o.path, in); break;
      case 4: overwrite_values(file, o.path, in); break;
      default:
        if (o.path != "/") {
          H5Ldelete(file, o.path.c_str(), H5P_DEFAULT);
          hid_t g = H5Gcreate2(file, o.path.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
          if (g >= 0) H5Gclose(g);
        }
        break;
    }
  }
  H5Fclose(file);
  H5Eclear2(H5E_DEFAULT);
}

}  // namespace shearcell::fuzz
