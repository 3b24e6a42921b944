#pragma once
// `shearcell-analyze export --format walls`: the Couette cell's four walls as triangulated
// surfaces, one legacy VTK file (ASCII UNSTRUCTURED_GRID of triangles) per snapshot (docs/visualisation.md), so that ParaView
// and OVITO show them beside the particles:
//  * inner and outer cylinders (radii R_i, R_o) from the bottom to the top plane,
//  * the top plane, an annulus R_i <= rho <= R_o at y_top,
//  * the bottom plane, the same annulus at y_b(t) of that snapshot: the run's law for an
//    oscillating bottom, the /controller log for a stress-controlled one (BottomMotion,
//    physics/bottom_motion.hpp, as the observers and `profiles --source snapshots`).
// Each circle is a regular polygon of `segments` vertices on the true radius (vertex j at angle
// 2 pi j / segments about +y, x = rho cos, z = rho sin); its chords lie at most
// rho (1 - cos(pi / segments)) inside (96 segments: 6.4e-3 <d> at R_o = 12).
// Cell data `wall`: 0 top, 1 bottom, 2 inner, 3 outer (the run file's /log/walls/wall).
// OUT is a ParaView file series, `STEM.vtk.series` (JSON: every frame's file and time); the frames
// are STEM_KKKKKK.vtk beside it (OVITO opens STEM_*.vtk as an animation, frame k = snapshot k).
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace shearcell::analysis {

struct WallMesh {
  std::vector<std::array<double, 3>> points;
  std::vector<std::array<std::int64_t, 3>> triangles;
  std::vector<int> wall;  // per triangle: 0 top, 1 bottom, 2 inner, 3 outer
};

WallMesh couette_wall_mesh(double r_inner, double r_outer, double y_bottom, double y_top, int segments);

struct WallExportInfo {
  std::size_t frames = 0;
  std::vector<double> bottom;  // y_b per frame
  std::vector<std::filesystem::path> files;  // the frames, then OUT
};

WallExportInfo export_walls(const std::string& run_file, const std::string& out, bool replace, int segments = 96);

}  // namespace shearcell::analysis
