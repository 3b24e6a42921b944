#include "analysis/particle_export.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>

#include "checkpoints/h5.hpp"
#include "checkpoints/output_guard.hpp"
#include "checkpoints/run_file.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

namespace shearcell::analysis {

namespace fs = std::filesystem;


std::unique_ptr<RunFileReader> open_run_for_export(const std::string& run_file) {
  if (!fs::exists(run_file)) throw InputError(shown(run_file) + ": no such run file");
  try {
    return std::make_unique<RunFileReader>(run_file);
  } catch (const FileError& e) {
    throw InputError(e.what());
  }
}

namespace {

// The snapshots of a run (Couette or periodic), frame by frame.
struct Frames {
  explicit Frames(const std::string& run_file) : path(run_file), reader(open_run_for_export(run_file)) {
    try {
      header = reader->header();
      times = reader->snapshot_times();
      diameters = reader->snapshot_diameters();
    } catch (const h5::ChecksumError&) {
      throw;
    } catch (const FileError& e) {
      throw InputError(e.what());
    }
  }
  Snapshot frame(std::size_t k) const {
    try {
      Snapshot s = reader->snapshot(k);
      const std::size_t n = diameters.size();
      if (s.r.size() < 3 * n || s.v.size() < 3 * n || s.w.size() < 3 * n)
        throw InputError(shown(path) + ": snapshot " + std::to_string(k) + " holds fewer than " + std::to_string(n) +
                         " particles");
      return s;
    } catch (const h5::ChecksumError&) {
      throw;
    } catch (const FileError& e) {
      throw InputError(e.what());
    }
  }
  std::string path;
  std::unique_ptr<RunFileReader> reader;
  RunHeader header;
  std::vector<double> times, diameters;
};

// The particles' columns: %.10g. Times and boxes are shortest_text's (a frame's t is the run file's
// exactly).
struct Num {
  char buf[40];
  const char* operator()(double x) {
    std::snprintf(buf, sizeof buf, "%.10g", x);
    return buf;
  }
};

// The axis-aligned box the particles live in: the Couette cell's bounding box (the bottom at its
// lowest over the frames), or the periodic box.
struct Box {
  std::array<double, 3> lo{}, hi{};
  bool periodic = false;
};
Box bounding_box(const RunHeader& h, const Frames& fr) {
  Box b;
  if (h.geometry == "periodic") {
    b.periodic = true;
    b.hi = h.box;
    return b;
  }
  double ymin = 0.0;
  if (h.bottom_mode == "oscillating") ymin = -std::abs(h.bottom_amplitude);
  // Any particle below (a stress-controlled bottom may sink): the box holds every centre.
  for (std::size_t k = 0; k < fr.times.size() && h.bottom_mode == "stress"; ++k) {
    const Snapshot s = fr.frame(k);
    for (std::size_t i = 0; i < fr.diameters.size(); ++i) ymin = std::min(ymin, s.r[3 * i + 1] - 0.5 * fr.diameters[i]);
  }
  b.lo = {-h.r_outer, ymin, -h.r_outer};
  b.hi = {h.r_outer, h.y_top, h.r_outer};
  return b;
}

void write_extxyz(const Frames& fr, const Box& box, std::ostream& os) {
  Num num;
  const std::size_t n = fr.diameters.size();
  std::string lattice;
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 3; ++c)
      lattice += std::string(lattice.empty() ? "" : " ") + shortest_text(a == c ? box.hi[a] - box.lo[a] : 0.0);
  std::string origin;
  for (int a = 0; a < 3; ++a) origin += std::string(a ? " " : "") + shortest_text(box.lo[a]);
  const char* pbc = box.periodic ? "T T T" : "F F F";
  for (std::size_t k = 0; k < fr.times.size(); ++k) {
    const Snapshot s = fr.frame(k);
    os << n << "\n"
       << "Lattice=\"" << lattice << "\" Origin=\"" << origin << "\" Time=" << shortest_text(fr.times[k])
       << " Frame=" << k << " Properties=species:S:1:pos:R:3:id:I:1:radius:R:1:diameter:R:1:velo:R:3:omega:R:3 pbc=\""
       << pbc << "\"\n";
    for (std::size_t i = 0; i < n; ++i) {
      os << "X";
      for (int c = 0; c < 3; ++c) os << ' ' << num(s.r[3 * i + c]);
      os << ' ' << i << ' ' << num(0.5 * fr.diameters[i]) << ' ' << num(fr.diameters[i]);
      for (int c = 0; c < 3; ++c) os << ' ' << num(s.v[3 * i + c]);
      for (int c = 0; c < 3; ++c) os << ' ' << num(s.w[3 * i + c]);
      os << '\n';
    }
  }
}

void write_lammps_dump(const Frames& fr, const Box& box, std::ostream& os) {
  Num num;
  const std::size_t n = fr.diameters.size();
  const char* bounds = box.periodic ? "pp pp pp" : "ff ff ff";
  for (std::size_t k = 0; k < fr.times.size(); ++k) {
    const Snapshot s = fr.frame(k);
    os << "ITEM: TIME\n" << shortest_text(fr.times[k]) << "\nITEM: TIMESTEP\n" << k << "\nITEM: NUMBER OF ATOMS\n" << n
       << "\nITEM: BOX BOUNDS " << bounds << "\n";
    for (int a = 0; a < 3; ++a) {
      os << shortest_text(box.lo[a]) << ' ';
      os << shortest_text(box.hi[a]) << '\n';
    }
    os << "ITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius diameter\n";
    for (std::size_t i = 0; i < n; ++i) {
      os << i << " 1";
      for (int c = 0; c < 3; ++c) os << ' ' << num(s.r[3 * i + c]);
      for (int c = 0; c < 3; ++c) os << ' ' << num(s.v[3 * i + c]);
      for (int c = 0; c < 3; ++c) os << ' ' << num(s.w[3 * i + c]);
      os << ' ' << num(0.5 * fr.diameters[i]) << ' ' << num(fr.diameters[i]) << '\n';
    }
  }
}

std::string xml_escaped(const std::string& s);

// XDMF 3: one Uniform grid per snapshot in a temporal collection, for ParaView's Xdmf3 readers
// (the Xdmf3 library). Two things the Xdmf3 library needs that the first version did not give:
//  * the snapshot's rows by the library's own HDF selection, "FILE:/snapshots/r|k 0 0:1 1 1:1 N 3:
//    K N 3" (start:stride:count:dataset dimensions). Its HyperSlab item reads a [K, N, 3] array
//    at the flat offset k instead of row k (snapshot k got particle 0's y, z, ... as its first x);
//  * a Polyvertex topology with its connectivity 0 ... N-1 and NodesPerElement 1: without them
//    the library builds no cells, and ParaView's Xdmf3 readers showed 0 points.
// The legacy XDMF (Xdmf2) reader does not know the selection syntax: use the .vtu series there.
void write_xdmf(const Frames& fr, const std::string& run_file, const fs::path& out, std::ostream& os) {
  const std::size_t n = fr.diameters.size();
  const fs::path out_dir = fs::absolute(out).parent_path();
  std::string h5 = fs::relative(fs::absolute(run_file), out_dir).string();
  if (h5.empty()) h5 = fs::absolute(run_file).string();
  h5 = xml_escaped(h5);
  const std::string K = std::to_string(fr.times.size()), N = std::to_string(n);
  std::string ids;
  ids.reserve(6 * n);
  for (std::size_t i = 0; i < n; ++i) {
    if (i) ids += ' ';
    ids += std::to_string(i);
  }
  os << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
     << "  <Grid Name=\"snapshots\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  const auto rows = [&](std::size_t k, const char* ds) {
    return "<DataItem Dimensions=\"" + N + " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" + h5 +
           ":/snapshots/" + ds + "|" + std::to_string(k) + " 0 0:1 1 1:1 " + N + " 3:" + K + " " + N + " 3</DataItem>";
  };
  for (std::size_t k = 0; k < fr.times.size(); ++k) {
    os << "   <Grid Name=\"t" << k << "\" GridType=\"Uniform\">\n"
       << "    <Time Value=\"" << shortest_text(fr.times[k]) << "\"/>\n"
       << "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << N << "\" NodesPerElement=\"1\">"
       << "<DataItem Dimensions=\"" << N << "\" NumberType=\"Int\" Format=\"XML\">" << ids << "</DataItem></Topology>\n"
       << "    <Geometry GeometryType=\"XYZ\">" << rows(k, "r") << "</Geometry>\n"
       << "    <Attribute Name=\"diameter\" AttributeType=\"Scalar\" Center=\"Node\"><DataItem Dimensions=\"" << N
       << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5 << ":/snapshots/d</DataItem></Attribute>\n"
       << "    <Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\">" << rows(k, "v") << "</Attribute>\n"
       << "    <Attribute Name=\"spin\" AttributeType=\"Vector\" Center=\"Node\">" << rows(k, "w") << "</Attribute>\n"
       << "   </Grid>\n";
  }
  os << "  </Grid>\n </Domain>\n</Xdmf>\n";
}

// Base64 of a VTK XML binary DataArray: UInt64 byte count, then the data, encoded together.
std::string base64_block(const void* data, std::size_t bytes) {
  static const char* const tab = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string raw(sizeof(std::uint64_t) + bytes, '\0');
  const std::uint64_t header = bytes;
  std::memcpy(raw.data(), &header, sizeof header);
  if (bytes) std::memcpy(raw.data() + sizeof header, data, bytes);
  std::string s;
  s.reserve((raw.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < raw.size(); i += 3) {
    const auto b = [&](std::size_t j) { return j < raw.size() ? static_cast<unsigned char>(raw[j]) : 0u; };
    const unsigned v = (b(i) << 16) | (b(i + 1) << 8) | b(i + 2);
    s += tab[(v >> 18) & 63];
    s += tab[(v >> 12) & 63];
    s += i + 1 < raw.size() ? tab[(v >> 6) & 63] : '=';
    s += i + 2 < raw.size() ? tab[v & 63] : '=';
  }
  return s;
}

template <class T>
void data_array(std::ostream& os, const char* type, const char* name, int components, const std::vector<T>& v) {
  os << "    <DataArray type=\"" << type << "\" Name=\"" << name << "\" NumberOfComponents=\"" << components
     << "\" NumberOfTuples=\"" << v.size() / components << "\" format=\"binary\">" << base64_block(v.data(), v.size() * sizeof(T)) << "</DataArray>\n";
}

void write_vtu_frame(const Frames& fr, std::size_t k, std::ostream& os) {
  const Snapshot s = fr.frame(k);
  const std::size_t n = fr.diameters.size();
  std::vector<double> r(s.r.begin(), s.r.begin() + 3 * n), v(s.v.begin(), s.v.begin() + 3 * n),
      w(s.w.begin(), s.w.begin() + 3 * n), radius(n);
  std::vector<std::int64_t> id(n), conn(n), offsets(n);
  std::vector<std::uint8_t> types(n, 1);  // VTK_VERTEX
  for (std::size_t i = 0; i < n; ++i) {
    radius[i] = 0.5 * fr.diameters[i];
    id[i] = conn[i] = static_cast<std::int64_t>(i);
    offsets[i] = static_cast<std::int64_t>(i + 1);
  }
  os << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
        "header_type=\"UInt64\">\n <UnstructuredGrid>\n  <FieldData>\n";
  data_array(os, "Float64", "TimeValue", 1, std::vector<double>{fr.times[k]});
  os << "  </FieldData>\n  <Piece NumberOfPoints=\"" << n << "\" NumberOfCells=\"" << n << "\">\n   <Points>\n";
  data_array(os, "Float64", "Points", 3, r);
  os << "   </Points>\n   <Cells>\n";
  data_array(os, "Int64", "connectivity", 1, conn);
  data_array(os, "Int64", "offsets", 1, offsets);
  data_array(os, "UInt8", "types", 1, types);
  os << "   </Cells>\n   <PointData Scalars=\"radius\" Vectors=\"velocity\">\n";
  data_array(os, "Int64", "id", 1, id);
  data_array(os, "Float64", "diameter", 1, fr.diameters);
  data_array(os, "Float64", "radius", 1, radius);
  data_array(os, "Float64", "velocity", 3, v);
  data_array(os, "Float64", "spin", 3, w);
  os << "   </PointData>\n  </Piece>\n </UnstructuredGrid>\n</VTKFile>\n";
}

// A file name inside XML text or a double-quoted attribute.
std::string xml_escaped(const std::string& s) {
  std::string o;
  for (const char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

std::string no_snapshots_message(const std::string& run_file, const std::string& what) {
  return shown(run_file) + ": /snapshots is empty (the run took none: output.snapshot_dt = 0, the default); " + what +
         "; make a run with snapshots, e.g. shearcell run CONFIG --set output.snapshot_dt=0.01 ...";
}

ParticleFormat parse_particle_format(const std::string& name) {
  if (name == "extxyz") return ParticleFormat::extxyz;
  if (name == "lammps-dump") return ParticleFormat::lammps_dump;
  if (name == "xdmf") return ParticleFormat::xdmf;
  if (name == "vtu") return ParticleFormat::vtu;
  throw InputError("--format = " + shown_quoted(name) + ": must be csv, extxyz, lammps-dump, xdmf, vtu or walls");
}

std::vector<fs::path> series_frame_files(const fs::path& out, const std::string& ext, std::size_t frames) {
  std::string stem = out.filename().string();
  for (const char* idx : {".pvd", ".series"})
    if (ends_with(stem, idx)) stem.resize(stem.size() - std::strlen(idx));
  if (ends_with(stem, "." + ext)) stem.resize(stem.size() - ext.size() - 1);
  std::vector<fs::path> files;
  char num[32];
  for (std::size_t k = 0; k < frames; ++k) {
    std::snprintf(num, sizeof num, "_%06zu.", k);
    files.push_back(out.parent_path() / (stem + num + ext));
  }
  return files;
}

ParticleExportInfo export_particles(const std::string& run_file, ParticleFormat format, const std::string& out,
                                    bool replace) {
  if (format == ParticleFormat::vtu && !ends_with(out, ".pvd"))
    throw InputError("export --format vtu: --out " + shown_quoted(out) +
                     " must end in .pvd (the collection; the frames STEM_KKKKKK.vtu are written beside it)");
  const Frames fr(run_file);
  if (fr.times.empty()) throw InputError(no_snapshots_message(run_file, "nothing to export"));
  ParticleExportInfo info;
  info.frames = fr.times.size();
  info.particles = fr.diameters.size();
  switch (format) {
    case ParticleFormat::extxyz:
    case ParticleFormat::lammps_dump: {
      const Box box = bounding_box(fr.header, fr);
      AtomicText text(out, replace);
      if (format == ParticleFormat::extxyz)
        write_extxyz(fr, box, text.stream());
      else
        write_lammps_dump(fr, box, text.stream());
      text.commit();
      break;
    }
    case ParticleFormat::xdmf: {
      AtomicText text(out, replace);
      write_xdmf(fr, run_file, out, text.stream());
      text.commit();
      break;
    }
    case ParticleFormat::vtu: {
      const std::vector<fs::path> files = series_frame_files(out, "vtu", fr.times.size());
      for (const fs::path& f : files) check_output(f, {run_file}, replace);
      for (std::size_t k = 0; k < files.size(); ++k) {
        AtomicText text(files[k], replace);
        write_vtu_frame(fr, k, text.stream());
        text.commit();
        info.files.push_back(files[k]);
      }
      AtomicText index(out, replace);
      std::ostream& os = index.stream();
      os << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n <Collection>\n";
      for (std::size_t k = 0; k < files.size(); ++k)
        os << "  <DataSet timestep=\"" << shortest_text(fr.times[k]) << "\" part=\"0\" file=\""
           << xml_escaped(files[k].filename().string()) << "\"/>\n";
      os << " </Collection>\n</VTKFile>\n";
      index.commit();
      break;
    }
  }
  info.files.emplace_back(out);
  return info;
}

}  // namespace shearcell::analysis
