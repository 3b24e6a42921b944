// `shearcell-analyze export` on a short simulated run: the XDMF description of /snapshots is
// well-formed XML whose grids reference the run file's datasets with their true dimensions (read
// back by the Xdmf3 library in tests/test_particle_export.cpp), and
// the CSV of /log/walls has one row per record and one column per dataset, with the values of
// the log.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "checkpoints/h5.hpp"
#include "checkpoints/run_file.hpp"
#include "support/programs.hpp"
#include "support/shortest.hpp"

using namespace shearcell;
namespace fs = std::filesystem;

namespace {

// A minimal XML reader: elements, attributes in double quotes, text, comments and the
// declaration; no entities, no CDATA. Fails (sets error) on anything not well-formed.
struct Element {
  std::string name;
  std::map<std::string, std::string> attrs;
  std::string text;
  std::vector<std::unique_ptr<Element>> children;
  std::vector<const Element*> all(const std::string& n) const {
    std::vector<const Element*> v;
    for (const auto& c : children)
      if (c->name == n) v.push_back(c.get());
    return v;
  }
  const Element* one(const std::string& n) const {
    const auto v = all(n);
    return v.size() == 1 ? v.front() : nullptr;
  }
  std::string attr(const std::string& k) const {
    const auto it = attrs.find(k);
    return it == attrs.end() ? std::string("<missing " + k + ">") : it->second;
  }
};

class XmlParser {
 public:
  explicit XmlParser(std::string s) : s_(std::move(s)) {}
  std::unique_ptr<Element> parse() {
    skip_misc();
    if (!starts("<")) return fail("no root element");
    auto root = element();
    if (!root) return nullptr;
    skip_misc();
    if (p_ != s_.size()) return fail("content after the root element");
    return root;
  }
  std::string error;

 private:
  std::unique_ptr<Element> fail(const std::string& what) {
    if (error.empty()) error = what + " at offset " + std::to_string(p_);
    return nullptr;
  }
  bool starts(const char* t) const { return s_.compare(p_, std::char_traits<char>::length(t), t) == 0; }
  void skip_ws() {
    while (p_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[p_]))) ++p_;
  }
  void skip_misc() {
    while (true) {
      skip_ws();
      if (starts("<?")) {
        const auto e = s_.find("?>", p_);
        if (e == std::string::npos) return;
        p_ = e + 2;
      } else if (starts("<!--")) {
        const auto e = s_.find("-->", p_);
        if (e == std::string::npos) return;
        p_ = e + 3;
      } else {
        return;
      }
    }
  }
  std::string name() {
    const std::size_t b = p_;
    while (p_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[p_])) || s_[p_] == '_' || s_[p_] == '-' ||
                              s_[p_] == ':' || s_[p_] == '.'))
      ++p_;
    return s_.substr(b, p_ - b);
  }
  std::unique_ptr<Element> element() {
    ++p_;  // '<'
    auto e = std::make_unique<Element>();
    e->name = name();
    if (e->name.empty()) return fail("empty element name");
    while (true) {
      skip_ws();
      if (starts("/>")) {
        p_ += 2;
        return e;
      }
      if (starts(">")) {
        ++p_;
        break;
      }
      const std::string k = name();
      if (k.empty()) return fail("bad attribute in <" + e->name + ">");
      skip_ws();
      if (!starts("=")) return fail("attribute " + k + " without a value");
      ++p_;
      skip_ws();
      if (!starts("\"")) return fail("attribute " + k + " not in double quotes");
      const auto end = s_.find('"', p_ + 1);
      if (end == std::string::npos) return fail("unterminated attribute " + k);
      if (e->attrs.count(k)) return fail("duplicate attribute " + k);
      e->attrs[k] = s_.substr(p_ + 1, end - p_ - 1);
      p_ = end + 1;
    }
    while (true) {
      if (p_ >= s_.size()) return fail("unterminated <" + e->name + ">");
      if (starts("<!--")) {
        skip_misc();
      } else if (starts("</")) {
        p_ += 2;
        const std::string n = name();
        skip_ws();
        if (n != e->name || !starts(">")) return fail("</" + n + "> closes <" + e->name + ">");
        ++p_;
        return e;
      } else if (starts("<")) {
        auto c = element();
        if (!c) return nullptr;
        e->children.push_back(std::move(c));
      } else {
        const auto lt = s_.find('<', p_);
        const std::string t = s_.substr(p_, lt == std::string::npos ? std::string::npos : lt - p_);
        if (t.find('&') != std::string::npos) return fail("entity in text (not expected)");
        e->text += t;
        p_ = lt == std::string::npos ? s_.size() : lt;
      }
    }
  }
  std::string s_;
  std::size_t p_ = 0;
};

std::vector<double> numbers(const std::string& s) {
  std::istringstream in(s);
  std::vector<double> v;
  double x;
  while (in >> x) v.push_back(x);
  return v;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\n\r"), e = s.find_last_not_of(" \t\n\r");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

class AnalysisExport : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("shearcell_analysis_export_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    const std::string ini = (dir_ / "empty.ini").string();
    { std::ofstream(ini).flush(); }
    const auto r = shearcell::testing::run_command(shearcell::testing::shearcell_bin() + " run " + ini +
                                                   " --set run.duration=0.05 --set output.snapshot_dt=0.01 --out " +
                                                   (dir_ / "run").string());
    ASSERT_EQ(r.status, 0) << r.output;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static shearcell::testing::CommandResult analyze(const std::string& args) {
    return shearcell::testing::run_command(std::string(SHEARCELL_BIN_DIR) + "/shearcell-analyze " + args);
  }
  static inline fs::path dir_;
};

// The HDF5 reference "FILE:/path" of an XDMF DataItem, resolved against the XDMF file's directory.
struct HdfRef {
  fs::path file;
  std::string path;
};
HdfRef hdf_ref(const Element& item, const fs::path& xdmf_dir) {
  const std::string t = trim(item.text);
  const auto colon = t.find(":/");
  if (colon == std::string::npos) return {};
  fs::path f = t.substr(0, colon);
  if (f.is_relative()) f = xdmf_dir / f;
  return {f, t.substr(colon + 1)};
}

}  // namespace

TEST_F(AnalysisExport, XdmfIsValidXmlReferencingTheSnapshotsWithTheirDimensions) {
  const fs::path run = dir_ / "run" / "run.h5";
  const fs::path sub = dir_ / "view";
  fs::create_directories(sub);
  const fs::path out = sub / "snapshots.xdmf";  // another directory: the reference must still resolve
  const auto r = analyze("export " + run.string() + " --xdmf --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_FALSE(fs::exists(out.string() + ".tmp"));

  const RunFileReader reader(run);
  const std::vector<double> times = reader.snapshot_times();
  const std::size_t K = times.size(), N = reader.snapshot_diameters().size();
  ASSERT_EQ(K, 6u);  // the initial state and five more
  ASSERT_EQ(N, static_cast<std::size_t>(reader.header().n_particles));

  XmlParser parser(slurp(out));
  const std::unique_ptr<Element> root = parser.parse();
  ASSERT_TRUE(root) << parser.error;
  EXPECT_EQ(root->name, "Xdmf");
  EXPECT_EQ(root->attr("Version"), "3.0");
  const Element* domain = root->one("Domain");
  ASSERT_TRUE(domain);
  const Element* series = domain->one("Grid");
  ASSERT_TRUE(series);
  EXPECT_EQ(series->attr("GridType"), "Collection");
  EXPECT_EQ(series->attr("CollectionType"), "Temporal");
  const auto grids = series->all("Grid");
  ASSERT_EQ(grids.size(), K);

  const h5::File h5 = h5::File::open_read(run);
  // An HDF DataItem: its reference resolves to the run file and a dataset of exactly its dimensions.
  const auto check_hdf = [&](const Element& item, const std::string& dataset, const std::vector<double>& dims) {
    SCOPED_TRACE(dataset);
    EXPECT_EQ(item.attr("Format"), "HDF");
    EXPECT_EQ(item.attr("NumberType"), "Float");
    EXPECT_EQ(item.attr("Precision"), "8");
    EXPECT_EQ(numbers(item.attr("Dimensions")), dims);
    const HdfRef ref = hdf_ref(item, out.parent_path());
    ASSERT_TRUE(fs::exists(ref.file)) << item.text;
    EXPECT_TRUE(fs::equivalent(ref.file, run)) << ref.file;
    EXPECT_EQ(ref.path, dataset);
    const h5::Dataset d = h5.dataset(dataset);
    std::vector<double> actual{static_cast<double>(d.rows())};
    for (hsize_t x : d.row_dims()) actual.push_back(static_cast<double>(x));
    EXPECT_EQ(actual, dims);
    EXPECT_EQ(d.type(), h5::Type::f64);
  };
  // Snapshot k's rows of a [K, N, 3] dataset by the Xdmf3 library's own selection
  // "FILE:PATH|start:stride:count:dataset dimensions" (its HyperSlab item reads the wrong rows).
  const auto check_rows = [&](const Element* parent, std::size_t k, const std::string& dataset) {
    SCOPED_TRACE(dataset + " snapshot " + std::to_string(k));
    ASSERT_TRUE(parent);
    const Element* item = parent->one("DataItem");
    ASSERT_TRUE(item);
    EXPECT_EQ(item->attr("Format"), "HDF");
    EXPECT_EQ(item->attr("NumberType"), "Float");
    EXPECT_EQ(item->attr("Precision"), "8");
    EXPECT_EQ(numbers(item->attr("Dimensions")), (std::vector<double>{double(N), 3.0}));
    const std::string text = trim(item->text);
    const auto bar = text.find('|');
    ASSERT_NE(bar, std::string::npos) << text;
    Element ref;
    ref.text = text.substr(0, bar);
    const HdfRef r = hdf_ref(ref, out.parent_path());
    ASSERT_TRUE(fs::exists(r.file)) << text;
    EXPECT_TRUE(fs::equivalent(r.file, run)) << r.file;
    EXPECT_EQ(r.path, dataset);
    std::string sel = text.substr(bar + 1);
    std::replace(sel.begin(), sel.end(), ':', ' ');
    EXPECT_EQ(numbers(sel), (std::vector<double>{double(k), 0, 0, 1, 1, 1, 1, double(N), 3, double(K), double(N), 3}));
    const h5::Dataset d = h5.dataset(dataset);
    EXPECT_EQ(d.rows(), K);
    EXPECT_EQ(d.row_dims(), (std::vector<hsize_t>{N, 3}));
    EXPECT_EQ(d.type(), h5::Type::f64);
  };
  for (std::size_t k = 0; k < K; ++k) {
    const Element& g = *grids[k];
    SCOPED_TRACE(g.attr("Name"));
    EXPECT_EQ(g.attr("GridType"), "Uniform");
    const Element* time = g.one("Time");
    ASSERT_TRUE(time);
    EXPECT_EQ(std::stod(time->attr("Value")), times[k]);  // 17 digits: the exact double
    const Element* topo = g.one("Topology");
    ASSERT_TRUE(topo);
    EXPECT_EQ(topo->attr("TopologyType"), "Polyvertex");
    EXPECT_EQ(topo->attr("NumberOfElements"), std::to_string(N));
    EXPECT_EQ(topo->attr("NodesPerElement"), "1");
    ASSERT_TRUE(topo->one("DataItem"));
    std::vector<double> ids(N);
    for (std::size_t i = 0; i < N; ++i) ids[i] = double(i);
    EXPECT_EQ(numbers(topo->one("DataItem")->text), ids);
    const Element* geo = g.one("Geometry");
    ASSERT_TRUE(geo);
    EXPECT_EQ(geo->attr("GeometryType"), "XYZ");
    check_rows(geo, k, "/snapshots/r");
    std::map<std::string, const Element*> attrs;
    for (const Element* a : g.all("Attribute")) attrs[a->attr("Name")] = a;
    ASSERT_EQ(attrs.size(), 3u);
    ASSERT_TRUE(attrs.count("diameter") && attrs.count("velocity") && attrs.count("spin"));
    EXPECT_EQ(attrs["diameter"]->attr("AttributeType"), "Scalar");
    EXPECT_EQ(attrs["diameter"]->attr("Center"), "Node");
    const Element* d = attrs["diameter"]->one("DataItem");
    ASSERT_TRUE(d);
    check_hdf(*d, "/snapshots/d", {double(N)});
    for (const auto& [name, ds] : {std::pair{"velocity", "/snapshots/v"}, std::pair{"spin", "/snapshots/w"}}) {
      EXPECT_EQ(attrs[name]->attr("AttributeType"), "Vector");
      EXPECT_EQ(attrs[name]->attr("Center"), "Node");
      check_rows(attrs[name], k, ds);
    }
  }
}

TEST_F(AnalysisExport, XdmfOfARunWithoutSnapshotsIsBadInput) {
  const std::string ini = (dir_ / "empty.ini").string();
  const auto sim = shearcell::testing::run_command(shearcell::testing::shearcell_bin() + " run " + ini +
                                                   " --set run.duration=0.01 --set output.snapshot_dt=0 --out " +
                                                   (dir_ / "nosnap").string());
  ASSERT_EQ(sim.status, 0) << sim.output;
  const std::string out = (dir_ / "nosnap.xdmf").string();
  const auto r = analyze("export " + (dir_ / "nosnap" / "run.h5").string() + " --xdmf --out " + out);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_NE(r.output.find("/snapshots is empty"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--set output.snapshot_dt="), std::string::npos) << r.output;  // how to get them
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".tmp"));
}

TEST_F(AnalysisExport, CsvOfTheWallLogHasOneRowPerRecordAndOneColumnPerDataset) {
  const fs::path run = dir_ / "run" / "run.h5";
  const fs::path out = dir_ / "walls.csv";
  const auto r = analyze("export " + run.string() + " --summary json --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const RunFileReader reader(run);
  const std::uint64_t n = reader.wall_count();
  ASSERT_GT(n, 100u);
  const std::vector<std::string> names = h5::File::open_read(run).group("/log/walls").children();
  ASSERT_EQ(names.size(), 12u);  // t wall glued pid d x y z jx jy jz vb
  EXPECT_NE(r.output.find("\"rows\": " + std::to_string(n)), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"columns\": 12"), std::string::npos) << r.output;

  std::ifstream f(out);
  std::string line;
  ASSERT_TRUE(std::getline(f, line));
  std::vector<std::string> header;
  {
    std::stringstream s(line);
    std::string c;
    while (std::getline(s, c, ',')) header.push_back(c);
  }
  EXPECT_EQ(header, names);  // name order, no [j] suffix for 1-D columns
  const WallColumns log = reader.read_walls();
  std::uint64_t rows = 0;
  while (std::getline(f, line)) {
    std::vector<double> v;
    std::stringstream s(line);
    std::string c;
    while (std::getline(s, c, ',')) {
      std::size_t used = 0;
      v.push_back(std::stod(c, &used));
      EXPECT_EQ(used, c.size()) << c;
      // the shortest text that reads back: 0.0027, not 0.0027000000000000001; integers as integers
      EXPECT_EQ(shearcell::testing::shortest_problem(v.back(), c), "") << "row " << rows;
      if (v.back() == std::trunc(v.back())) {
        EXPECT_EQ(c.find_first_of(".e"), std::string::npos) << c;
      }
    }
    ASSERT_EQ(v.size(), names.size()) << "row " << rows << ": " << line;
    // Every value is the log's exactly.
    const WallRecord w = log[rows];
    const std::map<std::string, double> expect{{"t", w.t},   {"wall", w.wall}, {"glued", w.glued}, {"pid", w.pid},
                                               {"d", w.d},   {"x", w.x},       {"y", w.y},         {"z", w.z},
                                               {"jx", w.jx}, {"jy", w.jy},     {"jz", w.jz},       {"vb", w.vb}};
    for (std::size_t j = 0; j < names.size(); ++j) EXPECT_EQ(v[j], expect.at(names[j])) << names[j] << " row " << rows;
    ++rows;
  }
  EXPECT_EQ(rows, n);
}

TEST_F(AnalysisExport, CsvOfTwoDimensionalSnapshotsNamesTheComponents) {
  const fs::path run = dir_ / "run" / "run.h5";
  const fs::path out = dir_ / "r.csv";
  const auto r = analyze("export " + run.string() + " --dataset /snapshots/r --summary json --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string csv = slurp(out);
  const std::string head = csv.substr(0, csv.find('\n'));
  // [K, N, 3]: one row per snapshot, N*3 columns r[0] ... r[3N-1].
  const std::size_t N = RunFileReader(run).snapshot_diameters().size();
  EXPECT_EQ(std::count(head.begin(), head.end(), ','), static_cast<long>(3 * N - 1));
  EXPECT_EQ(head.substr(0, 10), "r[0],r[1],");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 6);  // header, the initial state and five more
}

TEST(AnalysisExportXml, TheTestsXmlReaderRejectsMalformedDocuments) {
  for (const char* bad :
       {"<a><b></a></b>", "<a x=1/>", "<a x=\"1\" x=\"2\"/>", "<a>", "<a/><b/>", "text", "<a>&amp;</a>"}) {
    XmlParser p(bad);
    EXPECT_FALSE(p.parse()) << bad;
    EXPECT_FALSE(p.error.empty()) << bad;
  }
  XmlParser ok("<?xml version=\"1.0\" ?>\n<a k=\"v\"><!-- c --><b/>t<c>u</c></a>\n");
  const auto root = ok.parse();
  ASSERT_TRUE(root) << ok.error;
  EXPECT_EQ(root->attr("k"), "v");
  EXPECT_EQ(root->children.size(), 2u);
  EXPECT_EQ(root->one("c")->text, "u");
}
