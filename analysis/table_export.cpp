#include "analysis/table_export.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <vector>

#include "analysis/result_writer.hpp"
#include "checkpoints/checkpoint_file.hpp"
#include "checkpoints/h5.hpp"
#include "checkpoints/output_guard.hpp"
#include "checkpoints/run_file.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

namespace shearcell::analysis {

namespace {

struct Column {
  std::string name;
  std::unique_ptr<h5::Dataset> ds;
  std::size_t width = 1;
};


std::unique_ptr<h5::Dataset> try_dataset(const h5::File& f, const std::string& path) {
  try {
    return std::make_unique<h5::Dataset>(f.dataset(path));
  } catch (const FileError&) {
    return nullptr;
  }
}

}  // namespace

ExportInfo export_csv(const std::string& file, const std::string& path, const std::string& out, bool replace) {
  if (!std::filesystem::exists(file)) throw InputError(shown(file) + ": no such file");
  std::vector<Column> cols;
  std::uint64_t rows = 0;
  std::unique_ptr<h5::File> f;
  try {
    f = std::make_unique<h5::File>(h5::File::open_read(file));
    // Any HDF5 file exports, but not a shearcell file of a newer format: its columns may mean
    // something else. A checkpoint's format_version is its own (docs/checkpoints.md).
    struct Format {
      const char *attr, *what;
      int supported;
    };
    const bool checkpoint = f->root().has_attr("kind") && f->root().attr_string("kind") == "shearcell checkpoint";
    for (const Format& k : {checkpoint ? Format{"format_version", "checkpoint", checkpoint_format_version}
                                       : Format{"format_version", "run file", run_file_format_version},
                            Format{"result_format_version", "result file", result_format_version}})
      if (f->root().has_attr(k.attr) && f->root().attr_int64(k.attr) > k.supported)
        throw InputError(shown(file) + ": " + k.what + " format version " +
                         std::to_string(f->root().attr_int64(k.attr)) + " is newer than this program supports (" +
                         std::to_string(k.supported) + ")");
    if (!f->exists(path)) throw InputError(shown(file) + ": no dataset or group " + shown_quoted(path));
    if (auto ds = try_dataset(*f, path)) {
      const std::string base = path.substr(path.find_last_of('/') + 1);
      rows = ds->rows();
      cols.push_back({base.empty() ? "value" : base, std::move(ds), 0});
    } else {
      const h5::Group g = f->group(path);
      std::map<std::uint64_t, int> lengths;
      std::vector<Column> all;
      for (const std::string& name : g.children()) {
        const std::string child = (path == "/" ? "" : path) + "/" + name;
        if (auto d = try_dataset(*f, child)) {
          lengths[d->rows()]++;
          all.push_back({name, std::move(d), 0});
        }
      }
      if (all.empty()) throw InputError(shown(file) + ": group " + shown_quoted(path) + " holds no dataset");
      int best = 0;
      for (const auto& [len, n] : lengths)
        if (n >= best) {
          best = n;
          rows = len;
        }
      for (auto& c : all)
        if (c.ds->rows() == rows) cols.push_back(std::move(c));
    }
  } catch (const FileError& e) {
    throw InputError(e.what());
  }
  for (auto& c : cols) c.width = c.ds->row_size();

  AtomicText text(out, replace);
  std::ofstream& os = text.stream();
  bool first = true;
  for (const auto& c : cols) {
    for (std::size_t j = 0; j < c.width; ++j) {
      os << (first ? "" : ",") << c.name;
      if (c.width > 1 || c.ds->row_dims().size() > 0) os << "[" << j << "]";
      first = false;
    }
  }
  os << "\n";
  const std::uint64_t chunk = 65536;
  std::vector<std::vector<double>> buf(cols.size());
  for (std::uint64_t i0 = 0; i0 < rows; i0 += chunk) {
    const std::uint64_t i1 = std::min(rows, i0 + chunk);
    try {
      for (std::size_t k = 0; k < cols.size(); ++k) buf[k] = cols[k].ds->read<double>(i0, i1);
    } catch (const FileError& e) {
      throw InputError(e.what());
    }
    for (std::uint64_t i = 0; i < i1 - i0; ++i) {
      bool first_value = true;
      for (std::size_t k = 0; k < cols.size(); ++k)
        for (std::size_t j = 0; j < cols[k].width; ++j) {
          os << (first_value ? "" : ",") << shortest_text(buf[k][i * cols[k].width + j]);
          first_value = false;
        }
      os << "\n";
    }
  }
  std::size_t ncols = 0;
  for (const auto& c : cols) ncols += c.width;
  text.commit();
  return {rows, ncols};
}

}  // namespace shearcell::analysis
