// The HDF5 wrapper: attributes, growing datasets, ranges, resizing, and one-line FileErrors for
// missing, foreign, truncated and corrupted files.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "checkpoints/h5.hpp"
#include "core/error.hpp"
#include "tests/support/scratch.hpp"

namespace fs = std::filesystem;
using namespace shearcell;

namespace {

// A fresh directory per test, under the test temp dir.
fs::path test_dir() { return shearcell::testing::per_test_dir("shearcell_test_h5"); }

// The message of the FileError that f throws (fails the test if it throws nothing or another type).
template <class F> std::string file_error(F&& f) {
  try {
    f();
  } catch (const FileError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a FileError";
  return {};
}

void expect_one_line(const std::string& msg) { EXPECT_EQ(msg.find('\n'), std::string::npos) << msg; }

template <class T> std::vector<T> iota_vec(std::size_t n, T start) {
  std::vector<T> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<T>(start + static_cast<T>(i));
  return v;
}

}  // namespace

TEST(H5, AttributesRoundTrip) {
  const fs::path p = test_dir() / "a.h5";
  const std::string big(200000, 'x');  // past the 64 KiB limit of compact attribute storage
  const std::vector<double> arr{1.5, -2.0, 3.25};
  {
    h5::File f = h5::File::create(p);
    h5::Group& r = f.root();
    r.set_attr("i", 42);
    r.set_attr("i64", std::int64_t{-1234567890123});
    r.set_attr("u64", std::uint64_t{0xfedcba9876543210ULL});
    r.set_attr("x", 0.1);
    r.set_attr("s", std::string("couette"));
    r.set_attr("empty", std::string());
    r.set_attr("big", big);
    r.set_attr("arr", std::span<const double>(arr));
    r.set_attr("none", std::span<const double>());
    r.set_attr("i", 43);  // replaces
    h5::Group g = r.create_group("g");
    g.set_attr("units", "s");
    f.close();
  }
  const h5::File f = h5::File::open_read(p);
  const h5::Group& r = f.root();
  EXPECT_EQ(r.attr_int("i"), 43);
  EXPECT_EQ(r.attr_int64("i64"), -1234567890123);
  EXPECT_EQ(r.attr_uint64("u64"), 0xfedcba9876543210ULL);
  EXPECT_EQ(r.attr_double("x"), 0.1);
  EXPECT_EQ(r.attr_double("i"), 43.0);
  EXPECT_EQ(r.attr_string("s"), "couette");
  EXPECT_EQ(r.attr_string("empty"), "");
  EXPECT_EQ(r.attr_string("big"), big);
  EXPECT_EQ(r.attr_doubles("arr"), arr);
  EXPECT_TRUE(r.attr_doubles("none").empty());
  EXPECT_TRUE(r.has_attr("s"));
  EXPECT_FALSE(r.has_attr("nope"));
  EXPECT_EQ(f.group("g").attr_string("units"), "s");
  EXPECT_EQ(f.group("/g").path(), "/g");

  const std::string missing = file_error([&] { (void)r.attr_int("nope"); });
  EXPECT_EQ(missing, p.string() + ": attribute nope is missing");
  const std::string wrong = file_error([&] { (void)r.attr_int("s"); });
  EXPECT_NE(wrong.find("attribute s is not an integer"), std::string::npos) << wrong;
  const std::string not_string = file_error([&] { (void)r.attr_string("x"); });
  EXPECT_NE(not_string.find("attribute x is not a string"), std::string::npos) << not_string;
}

TEST(H5, OneDimensionalDatasetsOfEveryTypeAppendAcrossReopen) {
  const fs::path p = test_dir() / "d.h5";
  {
    h5::File f = h5::File::create(p);
    h5::Group g = f.root().create_group("log");
    g.create_dataset<double>("f64", {.row_dims = {}, .chunk_rows = 7}).append(iota_vec<double>(10, 0.5));
    g.create_dataset<std::int32_t>("i32").append(iota_vec<std::int32_t>(10, -5));
    g.create_dataset<std::uint8_t>("u8", {.row_dims = {}, .chunk_rows = 4, .compress = false})
        .append(iota_vec<std::uint8_t>(10, 250 - 10));
    g.create_dataset<std::int64_t>("i64").append(iota_vec<std::int64_t>(10, -(std::int64_t{1} << 40)));
    g.create_dataset<std::uint64_t>("u64").append(iota_vec<std::uint64_t>(10, ~std::uint64_t{0} - 30));
    f.close();
  }
  {
    h5::File f = h5::File::open_write(p);
    f.dataset("/log/f64").append(iota_vec<double>(15, 10.5));
    f.dataset("log/i32").append(iota_vec<std::int32_t>(15, 5));
    f.dataset("/log/u8").append(iota_vec<std::uint8_t>(5, 250));
    f.dataset("/log/i64").append(iota_vec<std::int64_t>(15, -(std::int64_t{1} << 40) + 10));
    f.dataset("/log/u64").append(iota_vec<std::uint64_t>(15, ~std::uint64_t{0} - 20));
    f.flush();
  }
  const h5::File f = h5::File::open_read(p);
  EXPECT_EQ(f.dataset("/log/f64").read<double>(), iota_vec<double>(25, 0.5));
  EXPECT_EQ(f.dataset("/log/i32").read<std::int32_t>(), iota_vec<std::int32_t>(25, -5));
  EXPECT_EQ(f.dataset("/log/u8").read<std::uint8_t>(), iota_vec<std::uint8_t>(15, 240));
  EXPECT_EQ(f.dataset("/log/i64").read<std::int64_t>(), iota_vec<std::int64_t>(25, -(std::int64_t{1} << 40)));
  EXPECT_EQ(f.dataset("/log/u64").read<std::uint64_t>(), iota_vec<std::uint64_t>(25, ~std::uint64_t{0} - 30));
  EXPECT_EQ(f.dataset("/log/u8").type(), h5::Type::u8);
  EXPECT_EQ(f.dataset("/log/u64").type(), h5::Type::u64);
  EXPECT_EQ(f.dataset("/log/i32").rows(), 25u);
  EXPECT_EQ(f.root().open_group("log").children(), (std::vector<std::string>{"f64", "i32", "i64", "u64", "u8"}));
  // Reading converts: an i32 column read as doubles.
  EXPECT_EQ(f.dataset("/log/i32").read<double>(0, 3), (std::vector<double>{-5, -4, -3}));
}

TEST(H5, RangesEqualWholeReads) {
  const fs::path p = test_dir() / "r.h5";
  h5::File f = h5::File::create(p);
  h5::Dataset ds = f.root().create_dataset<double>("t", {.row_dims = {}, .chunk_rows = 100});
  const std::vector<double> v = iota_vec<double>(1037, 0.25);
  for (std::size_t i = 0; i < v.size(); i += 97)
    ds.append(std::span<const double>(v).subspan(i, std::min<std::size_t>(97, v.size() - i)));
  const std::vector<double> whole = ds.read<double>();
  ASSERT_EQ(whole, v);
  std::vector<double> pieces;
  for (std::uint64_t i0 = 0; i0 < ds.rows(); i0 += 250) {
    const auto part = ds.read<double>(i0, std::min<std::uint64_t>(i0 + 250, ds.rows()));
    pieces.insert(pieces.end(), part.begin(), part.end());
  }
  EXPECT_EQ(pieces, whole);
  EXPECT_TRUE(ds.read<double>(5, 5).empty());
  const std::string msg = file_error([&] { (void)ds.read<double>(1000, 1038); });
  EXPECT_EQ(msg, p.string() + ": dataset /t: cannot read rows [1000, 1038) (length 1037)");
}

TEST(H5, MultiDimensionalDatasetsKeepTheirTrailingDims) {
  const fs::path p = test_dir() / "m.h5";
  {
    h5::File f = h5::File::create(p);
    h5::Dataset a = f.root().create_dataset<double>("prof", {.row_dims = {4}, .chunk_rows = 3});
    a.append(iota_vec<double>(8, 0));   // 2 rows
    a.append(iota_vec<double>(12, 8));  // 3 rows
    h5::Dataset b = f.root().create_dataset<double>("snap", {.row_dims = {5, 3}, .chunk_rows = 1});
    b.append(iota_vec<double>(15, 0));
    b.append(iota_vec<double>(30, 15));
    EXPECT_EQ(file_error([&] { a.append(iota_vec<double>(5, 0)); }),
              p.string() + ": dataset /prof: cannot append 5 values (not a multiple of the row size 4)");
    f.close();
  }
  const h5::File f = h5::File::open_read(p);
  const h5::Dataset a = f.dataset("prof");
  EXPECT_EQ(a.rows(), 5u);
  EXPECT_EQ(a.row_dims(), (std::vector<hsize_t>{4}));
  EXPECT_EQ(a.read<double>(), iota_vec<double>(20, 0));
  EXPECT_EQ(a.read<double>(2, 4), iota_vec<double>(8, 8));
  const h5::Dataset b = f.dataset("snap");
  EXPECT_EQ(b.rows(), 3u);
  EXPECT_EQ(b.row_size(), 15u);
  EXPECT_EQ(b.read<double>(1, 3), iota_vec<double>(30, 15));
}

TEST(H5, ResizeShrinksAndGrows) {
  const fs::path p = test_dir() / "z.h5";
  {
    h5::File f = h5::File::create(p);
    h5::Dataset ds = f.root().create_dataset<std::int32_t>("n", {.row_dims = {2}, .chunk_rows = 4});
    ds.append(iota_vec<std::int32_t>(20, 1));
    ds.resize(3);
    EXPECT_EQ(ds.rows(), 3u);
    f.close();
  }
  {
    h5::File f = h5::File::open_write(p);
    h5::Dataset ds = f.dataset("n");
    EXPECT_EQ(ds.read<std::int32_t>(), iota_vec<std::int32_t>(6, 1));
    ds.resize(5);  // grows with zeros
    EXPECT_EQ(ds.read<std::int32_t>(3, 5), std::vector<std::int32_t>(4, 0));
    ds.resize(4);
    ds.append(std::vector<std::int32_t>{70, 80});
  }
  const h5::File f = h5::File::open_read(p);
  EXPECT_EQ(f.dataset("n").read<std::int32_t>(), (std::vector<std::int32_t>{1, 2, 3, 4, 5, 6, 0, 0, 70, 80}));
}

TEST(H5, FixedDatasetsIncludingEmpty) {
  const fs::path p = test_dir() / "c.h5";
  {
    h5::File f = h5::File::create(p);
    f.root().write_dataset<double>("edges", std::vector<double>{0, 1, 2});
    f.root().write_dataset<std::uint64_t>("none", std::vector<std::uint64_t>{});
    h5::Dataset grid = f.root().write_dataset<std::int64_t>("grid", iota_vec<std::int64_t>(6, 0), {2, 3});
    EXPECT_EQ(file_error([&] { grid.append(iota_vec<std::int64_t>(3, 0)); }),
              p.string() + ": dataset /grid: cannot append (not an extendable dataset)");
    f.close();
  }
  const h5::File f = h5::File::open_read(p);
  EXPECT_EQ(f.dataset("edges").read<double>(), (std::vector<double>{0, 1, 2}));
  EXPECT_TRUE(f.dataset("none").read<std::uint64_t>().empty());
  EXPECT_EQ(f.dataset("none").rows(), 0u);
  const h5::Dataset grid = f.dataset("grid");
  EXPECT_EQ(grid.rows(), 2u);
  EXPECT_EQ(grid.row_dims(), (std::vector<hsize_t>{3}));
  EXPECT_EQ(grid.read<std::int64_t>(1, 2), iota_vec<std::int64_t>(3, 3));
}

TEST(H5, MissingForeignAndTruncatedFilesGiveOneLineErrors) {
  const fs::path dir = test_dir();
  const std::string missing = file_error([&] { (void)h5::File::open_read(dir / "nope.h5"); });
  EXPECT_EQ(missing, (dir / "nope.h5").string() + ": cannot open (no such file)");

  std::ofstream(dir / "run.h5") << "this is a text file, not HDF5\n";
  const std::string foreign = file_error([&] { (void)h5::File::open_read(dir / "run.h5"); });
  EXPECT_EQ(foreign, (dir / "run.h5").string() + ": not an HDF5 file");
  EXPECT_EQ(file_error([&] { (void)h5::File::open_write(dir / "run.h5"); }), foreign);

  const std::string isdir = file_error([&] { (void)h5::File::open_read(dir); });
  EXPECT_EQ(isdir, dir.string() + ": cannot open (is a directory)");

  const fs::path good = dir / "good.h5";
  {
    h5::File f = h5::File::create(good);
    f.root().create_dataset<double>("t").append(iota_vec<double>(100000, 0));
    f.root().set_attr("format_version", 1);
    f.close();
  }
  const fs::path half = dir / "half.h5";
  fs::copy_file(good, half);
  fs::resize_file(half, fs::file_size(good) / 2);
  const std::string truncated = file_error([&] { (void)h5::File::open_read(half); });
  expect_one_line(truncated);
  EXPECT_EQ(truncated.rfind(half.string() + ": cannot open (file truncated", 0), 0u) << truncated;
}

TEST(H5, CorruptedChunkNamesDatasetAndOperation) {
  const fs::path p = test_dir() / "run.h5";
  {
    h5::File f = h5::File::create(p);
    h5::Group walls = f.root().create_group("log").create_group("walls");
    std::vector<double> v(50000);
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = 1e-3 * static_cast<double>(i * i % 977);
    walls.create_dataset<double>("t", {.row_dims = {}, .chunk_rows = 50000}).append(v);
    f.close();
  }
  // Overwrite the middle of the only (compressed) chunk with garbage: its checksum fails.
  haddr_t addr = 0;
  hsize_t size = 0;
  {
    hid_t file = H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    hid_t ds = H5Dopen2(file, "/log/walls/t", H5P_DEFAULT);
    hsize_t offset[1] = {0};
    unsigned mask = 0;
    ASSERT_GE(H5Dget_chunk_info_by_coord(ds, offset, &mask, &addr, &size), 0);
    H5Dclose(ds);
    H5Fclose(file);
  }
  ASSERT_GT(size, 64u);
  {
    std::fstream io(p, std::ios::in | std::ios::out | std::ios::binary);
    io.seekp(static_cast<std::streamoff>(addr + size / 4));
    const std::string junk(size / 2, '\xA5');
    io.write(junk.data(), static_cast<std::streamsize>(junk.size()));
  }
  const h5::File f = h5::File::open_read(p);
  const h5::Dataset ds = f.dataset("/log/walls/t");
  EXPECT_EQ(file_error([&] { (void)ds.read<double>(); }),
            p.string() + ": dataset /log/walls/t: rows [0, 50000) fail their checksum (the data is damaged on disk)");
}

TEST(H5, ExistsAndMissingObjects) {
  const fs::path p = test_dir() / "e.h5";
  h5::File f = h5::File::create(p);
  f.root().create_group("log").create_group("walls").create_dataset<double>("t");
  EXPECT_TRUE(f.exists("/log"));
  EXPECT_TRUE(f.exists("/log/walls/t"));
  EXPECT_TRUE(f.exists("log/walls"));
  EXPECT_FALSE(f.exists("/log/walls/x"));
  EXPECT_FALSE(f.exists("/nope/walls"));
  EXPECT_FALSE(f.exists("/log/walls/t/deeper"));
  EXPECT_EQ(file_error([&] { (void)f.dataset("/log/walls/x"); }), p.string() + ": dataset /log/walls/x is missing");
  EXPECT_EQ(file_error([&] { (void)f.group("/series"); }), p.string() + ": group /series is missing");
  EXPECT_EQ(file_error([&] { (void)f.root().open_group("log").open_dataset("x"); }),
            p.string() + ": dataset /log/x is missing");
}
