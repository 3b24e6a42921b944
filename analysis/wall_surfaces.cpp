#include "analysis/wall_surfaces.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <numbers>

#include "analysis/particle_export.hpp"
#include "checkpoints/h5.hpp"
#include "checkpoints/output_guard.hpp"
#include "checkpoints/run_file.hpp"
#include "core/error.hpp"
#include "core/json.hpp"
#include "core/text.hpp"
#include "physics/bottom_motion.hpp"

namespace shearcell::analysis {

namespace fs = std::filesystem;

WallMesh couette_wall_mesh(double r_inner, double r_outer, double y_bottom, double y_top, int segments) {
  WallMesh m;
  const int M = segments;
  // Two rings of M vertices (a, b), joined quad by quad; `flip` turns the triangles over so that
  // every face's normal points into the cell.
  const auto band = [&](double ra, double ya, double rb, double yb, int wall, bool flip) {
    const auto base = static_cast<std::int64_t>(m.points.size());
    for (const auto& [r, y] : {std::pair{ra, ya}, std::pair{rb, yb}})
      for (int j = 0; j < M; ++j) {
        const double th = 2.0 * std::numbers::pi * j / M;
        m.points.push_back({r * std::cos(th), y, r * std::sin(th)});
      }
    for (int j = 0; j < M; ++j) {
      const std::int64_t a0 = base + j, a1 = base + (j + 1) % M, b0 = a0 + M, b1 = a1 + M;
      std::array<std::int64_t, 3> t1{a0, b0, a1}, t2{a1, b0, b1};
      if (flip) {
        std::swap(t1[1], t1[2]);
        std::swap(t2[1], t2[2]);
      }
      m.triangles.push_back(t1);
      m.triangles.push_back(t2);
      m.wall.push_back(wall);
      m.wall.push_back(wall);
    }
  };
  band(r_inner, y_top, r_outer, y_top, 0, false);
  band(r_inner, y_bottom, r_outer, y_bottom, 1, true);
  band(r_inner, y_bottom, r_inner, y_top, 2, false);
  band(r_outer, y_bottom, r_outer, y_top, 3, true);
  return m;
}

namespace {

void write_vtk(const WallMesh& m, double t, std::ostream& os) {
  os << "# vtk DataFile Version 3.0\nshearcell walls t = " << shortest_text(t)
     << " s\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS " << m.points.size() << " double\n";
  for (const auto& p : m.points) {
    os << shortest_text(p[0]) << ' ';
    os << shortest_text(p[1]) << ' ';
    os << shortest_text(p[2]) << '\n';
  }
  os << "CELLS " << m.triangles.size() << ' ' << 4 * m.triangles.size() << "\n";
  for (const auto& tr : m.triangles) os << "3 " << tr[0] << ' ' << tr[1] << ' ' << tr[2] << '\n';
  os << "CELL_TYPES " << m.triangles.size() << "\n";
  for (std::size_t i = 0; i < m.triangles.size(); ++i) os << "5\n";  // VTK_TRIANGLE
  os << "CELL_DATA " << m.triangles.size() << "\nSCALARS wall int 1\nLOOKUP_TABLE default\n";
  for (int w : m.wall) os << w << '\n';
}

void commit_text(const fs::path& out, bool replace, const auto& write) {
  OutputFile file(out, replace);
  {
    std::ofstream os(file.temporary(), std::ios::binary);
    if (!os) throw FileError(shown(out.string()) + ": cannot write the result (" + std::strerror(errno) + ")");
    write(os);
    os.close();
    if (!os) throw FileError(shown(file.temporary().string()) + ": cannot write the result: write failed");
  }
  file.commit();
}

}  // namespace

WallExportInfo export_walls(const std::string& run_file, const std::string& out, bool replace, int segments) {
  const std::string suffix = ".vtk.series";
  if (out.size() < suffix.size() || out.compare(out.size() - suffix.size(), suffix.size(), suffix) != 0)
    throw InputError("export --format walls: --out " + shown_quoted(out) +
                     " must end in .vtk.series (ParaView's file series; the frames STEM_KKKKKK.vtk are written beside it)");
  const std::unique_ptr<RunFileReader> reader = open_run_for_export(run_file);
  RunHeader h;
  WallExportInfo info;
  std::vector<double> times;
  std::vector<ControllerRow> steps;
  try {
    h = reader->header();
    if (h.geometry != "couette")
      throw InputError(shown(run_file) + ": a " + shown(h.geometry) + " cell has no walls to export");
    times = reader->snapshot_times();
    if (h.bottom_mode == "stress") steps = reader->controller();
  } catch (const h5::ChecksumError&) {
    throw;
  } catch (const FileError& e) {
    throw InputError(e.what());
  }
  if (times.empty()) throw InputError(no_snapshots_message(run_file, "the walls are exported at the snapshots' times"));
  BottomMotion bottom;
  bottom.mode = h.bottom_mode == "oscillating" ? BottomMode::oscillating
                : h.bottom_mode == "stress"    ? BottomMode::stress
                                               : BottomMode::fixed;
  bottom.oscillation = {h.bottom_amplitude, h.bottom_angular_frequency, h.bottom_phase};
  bottom.steps = steps;

  const std::vector<fs::path> files = series_frame_files(out, "vtk", times.size());
  for (const fs::path& f : files) check_output(f, {run_file}, replace);
  info.frames = times.size();
  for (std::size_t k = 0; k < times.size(); ++k) {
    const double yb = bottom.position(times[k]);
    info.bottom.push_back(yb);
    const WallMesh m = couette_wall_mesh(h.r_inner, h.r_outer, yb, h.y_top, segments);
    commit_text(files[k], replace, [&](std::ostream& os) { write_vtk(m, times[k], os); });
    info.files.push_back(files[k]);
  }
  commit_text(out, replace, [&](std::ostream& os) {
    os << "{\n  \"file-series-version\": \"1.0\",\n  \"files\": [\n";
    for (std::size_t k = 0; k < files.size(); ++k)
      os << "    " << json_text({{"name", files[k].filename().string()}, {"time", times[k]}})
         << (k + 1 < files.size() ? "," : "") << "\n";
    os << "  ]\n}\n";
  });
  info.files.emplace_back(out);
  return info;
}

}  // namespace shearcell::analysis
