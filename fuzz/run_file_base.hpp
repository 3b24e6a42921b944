#pragma once
// The small valid run file the run-file fuzz targets edit (fuzz_run_file: the reader,
// fuzz_run_append: the writer's side): 3 particles, 2 y bins, 1 shell, one glued particle, every
// table non-empty. Built once per process in the scratch directory.
#include <hdf5.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "checkpoints/run_file.hpp"
#include "engine/scene/config.hpp"
#include "fuzz/fuzz_support.hpp"
#include "fuzz/h5_edit.hpp"

namespace shearcell::fuzz {

struct BaseRunFile {
  std::vector<std::uint8_t> bytes;
  std::vector<H5Object> objects;
};

namespace detail {
// h5repack's layout option for a dataset: contiguous, or chunks of at most 16 rows (each row whole).
inline std::string repack_layout(hid_t file, const H5Object& o, bool contiguous) {
  if (contiguous) return {};
  hid_t ds = H5Dopen2(file, o.path.c_str(), H5P_DEFAULT);
  if (ds < 0) return {};
  hid_t space = H5Dget_space(ds);
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> dims(rank > 0 ? rank : 0);
  if (rank > 0) H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  hid_t dcpl = H5Dget_create_plist(ds);
  const bool chunked = H5Pget_layout(dcpl) == H5D_CHUNKED;
  H5Pclose(dcpl);
  H5Sclose(space);
  H5Dclose(ds);
  if (!chunked || rank < 1) return {};
  std::string chunk = "16";
  for (int i = 1; i < rank; ++i) chunk += "x" + std::to_string(std::max<hsize_t>(dims[i], 1));
  return " -l '" + o.path + ":CHUNK=" + chunk + "'";
}
}  // namespace detail

// contiguous: every dataset laid out contiguously (what the reader target uses: 5x smaller and
// 100x faster to fuzz than the writer's compressed 64 Ki-row chunks, and the reader must not care
// about the layout); otherwise uncompressed chunks of 16 rows, which extend as the writer's do.
// Kept as written if h5repack (hdf5-tools) is missing.
inline BaseRunFile base_run_file(bool contiguous) {
  BaseRunFile out;
  const auto path = scratch_dir() / "base-run.h5";
  RunHeader h;
  h.config = to_ini(parse_config_text("", {"particles.n=3"}));
  h.n_particles = 3;
  h.r_inner = 8, h.r_outer = 12, h.height = 5, h.y_top = 5;
  h.top_omega = 10, h.bottom_angular_frequency = 230, h.wall_period = 2 * M_PI / 230, h.t_end = 0.1;
  RunLayout layout;
  layout.y_edges = {0, 2.5, 5};
  layout.r_edges = {8, 12};
  layout.diameters = {1, 0.9, 1.1};
  layout.glued = {{8.5}, {5}, {0}, {1}};
  RunFileWriter w = RunFileWriter::create(path, h, layout);
  for (int i = 0; i < 5; ++i) {
    w.append_wall(WallRecord{0.01 * i, std::uint8_t(i % 4), std::uint8_t(i == 2), i % 3, 1.0, 9, 1, 2, 0.1, 0.2, 0.3, 0});
    SeriesRow s;
    s.t = 0.02 * i;
    s.events = i;
    w.append_series(s);
    w.append_controller(ControllerRow{0.02 * i, 0, 0, 1});
  }
  ProfileWindow win;
  win.t_to = 0.05;
  win.n_samples = 2;
  win.y = {{0.4, 0.5}, {1, 2}, {0.1, 0.2}, {1, 1}, {3, 4}};
  win.r = {{0.45}, {1.5}, {0.15}, {1}, {7}};
  w.append_profile(win);
  const std::vector<double> r(9, 1.0), v(9, 0.5), om(9, 0.0);
  w.append_snapshot(0.05, r, v, om);
  w.set_t_end(0.1);
  w.close();
  std::string layouts = contiguous ? " -l CONTI" : "";
  if (!contiguous) {
    hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f >= 0) {
      for (const H5Object& o : list_objects(path))
        if (o.dataset) layouts += detail::repack_layout(f, o, contiguous);
      H5Fclose(f);
    }
  }
  const auto small = scratch_dir() / "base-run-small.h5";
  const std::string repack = "h5repack -f NONE" + layouts + " '" + path.string() + "' '" + small.string() + "' 2>/dev/null";
  if (std::system(repack.c_str()) == 0) std::filesystem::rename(small, path);
  std::ifstream in(path, std::ios::binary);
  out.bytes.assign(std::istreambuf_iterator<char>(in), {});
  out.objects = list_objects(path);
  return out;
}

}  // namespace shearcell::fuzz
