#pragma once
// `shearcell-analyze export --format F`: a run's /snapshots in the formats visualisation tools
// read (docs/visualisation.md), one frame per snapshot, every particle with its id, diameter and
// radius, velocity and spin, and each frame's time t.
//  * extxyz: extended XYZ, one file, frames one after another (OVITO, ASE, VMD). Header line:
//    Lattice / Origin (the cell's bounding box; a periodic box with pbc="T T T"), Time, and
//    Properties=species:S:1:pos:R:3:id:I:1:radius:R:1:diameter:R:1:velo:R:3:omega:R:3 (species X).
//  * lammps-dump: LAMMPS text dump, one file (OVITO, ASE's lammps-dump-text): ITEM: TIME t,
//    ITEM: TIMESTEP k (the snapshot index), box bounds, and the columns id type x y z vx vy vz
//    omegax omegay omegaz radius diameter (type 1; ids are the run's 0 ... N-1).
//  * xdmf: an XDMF 3 description of /snapshots referencing the run file (nothing copied; for
//    ParaView's Xdmf3 readers): one Polyvertex grid per snapshot (particle_export.cpp says why
//    it selects rows as it does).
//  * vtu: OUT is a ParaView collection (.pvd) naming one VTK XML unstructured grid per snapshot,
//    STEM_KKKKKK.vtu beside it (vertices, point data id, diameter, radius, velocity, spin; field
//    data TimeValue), binary (base64) Float64.
// Numbers in the text formats carry 10 significant digits (positions to 1e-9 <d>).
// Every file is written to a temporary of its own and renamed (OutputFile); the frame files of a
// series are checked with check_output before any is written, then the index last.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace shearcell {
class RunFileReader;
}

namespace shearcell::analysis {

enum class ParticleFormat { extxyz, lammps_dump, xdmf, vtu };

// "extxyz", "lammps-dump", "xdmf", "vtu" (InputError naming the valid ones otherwise).
ParticleFormat parse_particle_format(const std::string& name);

struct ParticleExportInfo {
  std::size_t frames = 0, particles = 0;
  std::vector<std::filesystem::path> files;  // every file written, the index (OUT) last
};

// The files a series format writes beside `out` (vtu: the .vtu frames; others none), for
// check_output before any work. `frames` = the run's snapshot count.
std::vector<std::filesystem::path> series_frame_files(const std::filesystem::path& out, const std::string& ext,
                                                      std::size_t frames);

ParticleExportInfo export_particles(const std::string& run_file, ParticleFormat format, const std::string& out,
                                    bool replace);

// The run file's reader; a missing, foreign, truncated or newer file is an InputError (exit 2).
// Unlike RunInput it takes a periodic run too.
std::unique_ptr<RunFileReader> open_run_for_export(const std::string& run_file);

// The one-line error for a run without snapshots, with how to get them.
std::string no_snapshots_message(const std::string& run_file, const std::string& what);

}  // namespace shearcell::analysis
