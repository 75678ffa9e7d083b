// Results file writing on top of the thin HDF5 wrapper.
#include "io/results.hpp"

#include <granframe/detail/hdf5_journal.hpp>
#include <granframe/snapshot.hpp>

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

namespace granframe {

namespace fs = std::filesystem;

namespace {
// A live file this Results does not continue (left by a killed run) is kept, not clobbered:
// rolled back to its last flush first, since its journal would not follow the rename.
void keep_aside(const std::string& live) {
  std::error_code ec;
  if (!fs::exists(live, ec)) return;
  h5::roll_back_interrupted_flush(live);
  fs::rename(live, live + ".bak");
}

// Readers see the old file or the new one, never a partial one.
void write_text_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << text;
    out.close();
    if (!out) throw std::runtime_error("cannot write " + tmp);
  }
  fs::rename(tmp, path);
}
}  // namespace

std::string Results::xdmf_path_for(const std::string& path) {
  fs::path p(path);
  if (p.extension() == ".h5") p.replace_extension(".xdmf");
  else p += ".xdmf";
  return p.string();
}

Results::Results(const std::string& path) : path_(path), live_path_(live_path_for(path)) {
  keep_aside(live_path_);
  file_ = h5::File::create(live_path_, h5::Journal::undo);
  open_live();
  series_group_ = root_.group("series");
  root_.group("observers");
  // From here on a kill leaves a file with the groups, even before the run's first flush.
  file_.flush();
}

void Results::open_live() {
  file_.keep_metadata_until_flush();
  root_ = file_.root();
}

Results::Results(const std::string& path, std::int64_t last_step, const std::string& from)
    : path_(path), live_path_(live_path_for(path)) {
  const std::string source = from.empty() ? path : from;
  h5::roll_back_interrupted_flush(source);
  if (source != live_path_) {
    // Copy beside, then rename: a crash during the copy leaves no half-copied live file.
    keep_aside(live_path_);
    const std::string part = live_path_ + ".part";
    fs::copy_file(source, part, fs::copy_options::overwrite_existing);
    fs::rename(part, live_path_);
  }
  file_ = h5::File::open(live_path_, true, h5::Journal::undo);
  open_live();
  series_group_ = root_.group("series");
  root_.group("observers");
  std::size_t keep = 0;
  if (series_group_.exists("step"))
    for (double s : series_group_.read_double("step")) {
      if (s > static_cast<double>(last_step)) break;
      ++keep;
    }
  for (auto& name : series_group_.children()) {
    auto it = series_.emplace(name, h5::Series(series_group_, name)).first;
    it->second.truncate(std::min(keep, it->second.size()));
    while (it->second.size() < keep) it->second.append(std::numeric_limits<double>::quiet_NaN());
  }
  rows_ = keep;
}

Results::~Results() {
  try {
    close();
  } catch (...) {
  }
}

void Results::set_meta(const std::map<std::string, std::string>& text, const std::map<std::string, std::int64_t>& ints) {
  h5::Group meta = root_.group("meta");
  for (auto& [k, v] : text) meta.set_attr(k, v);
  for (auto& [k, v] : ints) meta.set_attr(k, v);
}

void Results::append_series(const std::vector<std::pair<std::string, double>>& row) {
  for (auto& [name, value] : row) {
    auto it = series_.find(name);
    if (it == series_.end()) {
      it = series_.emplace(name, h5::Series(series_group_, name)).first;
      for (std::size_t k = 0; k < rows_; ++k) it->second.append(std::numeric_limits<double>::quiet_NaN());
    }
    it->second.append(value);
  }
  ++rows_;
  // A quantity missing from this row keeps the columns aligned with NaN.
  for (auto& [name, s] : series_)
    if (s.size() < rows_) s.append(std::numeric_limits<double>::quiet_NaN());
}

void Results::snapshot(const Context& ctx) { write_snapshot(ctx, root_); }

namespace {
// Writes each dataset at the observer's group root (latest values) and under <step>/ (history);
// the step group is made on first write so an observer that writes nothing leaves no trace.
class GroupOutput final : public ObserverOutput {
 public:
  GroupOutput(h5::Group& file_root, h5::Group group, std::string step_name)
      : file_root_(file_root), root_(std::move(group)), step_name_(std::move(step_name)) {}
  void write(const std::string& name, std::span<const double> data, const std::vector<std::size_t>& dims,
             const std::string& unit, const std::string& doc) override {
    for (auto* g : targets()) {
      g->write(name, data, dims);
      tag(*g, name, unit, doc);
    }
  }
  void write(const std::string& name, std::span<const std::int64_t> data, const std::vector<std::size_t>& dims,
             const std::string& unit, const std::string& doc) override {
    for (auto* g : targets()) {
      g->write(name, data, dims);
      tag(*g, name, unit, doc);
    }
  }
  void attribute(const std::string& name, double value) override {
    for (auto* g : targets()) g->set_attr(name, value);
  }
  void attribute(const std::string& name, const std::string& value) override {
    for (auto* g : targets()) g->set_attr(name, value);
  }
  h5::Group* file_root() override { return &file_root_; }

 private:
  std::array<h5::Group*, 2> targets() {
    if (!step_.valid()) step_ = root_.group(step_name_);
    return {&root_, &step_};
  }
  static void tag(h5::Group& g, const std::string& name, const std::string& unit, const std::string& doc) {
    g.set_dataset_attr(name, "unit", unit.empty() ? "-" : unit);
    g.set_dataset_attr(name, "doc", doc);
  }
  h5::Group& file_root_;
  h5::Group root_, step_;
  std::string step_name_;
};
}  // namespace

std::unique_ptr<ObserverOutput> Results::observer_output(const std::string& name, std::int64_t step) {
  return std::make_unique<GroupOutput>(root_, root_.group("observers/" + name), snapshot_name(step));
}

void Results::diagnostics(const std::string& reason, const std::string& text, std::int64_t step, double time) {
  h5::Group d = root_.group("diagnostics");
  d.set_attr("reason", reason);
  d.set_attr("step", static_cast<std::int64_t>(step));
  d.set_attr("time", time);
  d.write_string("report", text);
}

void Results::stage_limit_note(const std::string& stage, const std::string& limit, std::int64_t step, double time) {
  h5::Group g = root_.group("stages_at_limit").group(stage);
  g.set_attr("limit", limit);
  g.set_attr("step", static_cast<std::int64_t>(step));
  g.set_attr("time", time);
}

namespace {
std::string data_item(const std::string& h5_name, const std::string& dataset, std::size_t n, std::size_t components,
                      const char* number_type, int precision) {
  const std::string dims = components > 1 ? fmt::format("{} {}", n, components) : fmt::format("{}", n);
  return fmt::format(R"(<DataItem Dimensions="{}" NumberType="{}" Precision="{}" Format="HDF">{}:{}</DataItem>)", dims,
                     number_type, precision, h5_name, dataset);
}

std::string attribute(const std::string& name, const std::string& item, std::size_t components) {
  return fmt::format(R"(        <Attribute Name="{}" AttributeType="{}" Center="Node">{}</Attribute>
)", name, components == 3 ? "Vector" : "Scalar", item);
}

// Each distinct particle count needs its connectivity 0..n-1 (Xdmf3 readers make no cells
// from a Polyvertex without it): one small dataset shared by all snapshots of that size.
std::string vertex_index(h5::Group& root, std::size_t n) {
  const std::string name = fmt::format("xdmf/vertex_index_{}", n);
  if (!root.exists(name)) {
    std::vector<std::int64_t> index(n);
    for (std::size_t i = 0; i < n; ++i) index[i] = static_cast<std::int64_t>(i);
    root.write(name, std::span<const std::int64_t>(index), {n});
  }
  return "/" + name;
}
}  // namespace

// XDMF 3 (read by ParaView's Xdmf3 and legacy XDMF readers, VisIt): a temporal collection with
// one Polyvertex grid per /snapshots/<step>, attributes radius, velocity, angular_velocity, id,
// material, particle fields, and the pressure of any observer (particle_stress) that wrote
// <observer>/<step>/pressure for that same step with one value per particle.
std::string Results::xdmf_text(const std::string& h5_name) {
  std::string grids;
  if (!root_.exists("snapshots")) return {};
  h5::Group snaps = root_.open_group("snapshots");
  const auto steps = snaps.children();
  std::vector<std::string> observers;
  if (root_.exists("observers")) observers = root_.open_group("observers").children();
  for (const auto& step : steps) {
    h5::Group g = snaps.open_group(step);
    if (!g.exists("particles/position") || !g.has_attr("time")) continue;
    const h5::Dims pd = g.dims("particles/position");
    if (pd.size() != 2 || pd[1] != 3) continue;
    const std::size_t n = pd[0];
    const std::string base = "/snapshots/" + step + "/particles/";
    std::string attrs;
    h5::Group pg = g.open_group("particles");
    auto add = [&](const std::string& label, const std::string& member, const std::string& dataset, const char* type,
                   int precision) {
      if (!pg.exists(member)) return;
      const h5::Dims d = pg.dims(member);
      if (d.empty() || d[0] != n || d.size() > 2 || (d.size() == 2 && d[1] != 3)) return;
      const std::size_t c = d.size() == 2 ? 3 : 1;
      attrs += attribute(label, data_item(h5_name, dataset, n, c, type, precision), c);
    };
    add("radius", "radius", base + "radius", "Float", 8);
    add("velocity", "velocity", base + "velocity", "Float", 8);
    add("angular_velocity", "angular_velocity", base + "angular_velocity", "Float", 8);
    add("id", "id", base + "id", "Int", 8);
    add("material", "material", base + "material", "Int", 4);
    if (pg.exists("field"))
      for (const auto& f : pg.open_group("field").children()) add(f, "field/" + f, base + "field/" + f, "Float", 8);
    bool pressure_named = false;
    for (const auto& o : observers) {
      const std::string ds = "observers/" + o + "/" + step + "/pressure";
      if (!root_.exists(ds)) continue;
      const h5::Dims d = root_.dims(ds);
      if (d.size() != 1 || d[0] != n) continue;
      // The first such observer gives "pressure"; any other one is named after itself.
      const std::string label = pressure_named ? o + ".pressure" : "pressure";
      pressure_named = true;
      attrs += attribute(label, data_item(h5_name, "/" + ds, n, 1, "Float", 8), 1);
    }
    const std::string index = vertex_index(root_, n);
    grids += fmt::format(R"(      <Grid Name="step {}" GridType="Uniform">
        <Time Value="{:.17g}"/>
        <Topology TopologyType="Polyvertex" NumberOfElements="{}" NodesPerElement="1">{}</Topology>
        <Geometry GeometryType="XYZ">{}</Geometry>
{}      </Grid>
)", step, g.attr_double("time"), n, data_item(h5_name, index, n, 1, "Int", 8),
                         data_item(h5_name, base + "position", n, 3, "Float", 8), attrs);
  }
  if (grids.empty()) return {};
  return R"(<?xml version="1.0" ?>
<!-- Written by granframe beside its results file: open this in ParaView (particles at each snapshot). -->
<Xdmf Version="3.0">
  <Domain>
    <Grid Name="particles" GridType="Collection" CollectionType="Temporal">
)" + grids + R"(    </Grid>
  </Domain>
</Xdmf>
)";
}

void Results::flush() {
  for (auto& [_, s] : series_) s.flush();
  // The index is built first: it may add /xdmf/vertex_index_N, which the flush then includes.
  const std::string xdmf = xdmf_text(fs::path(live_path_).filename().string());
  file_.flush();
  if (!xdmf.empty()) write_text_atomically(xdmf_path_for(path_), xdmf);
}

void Results::close() {
  if (!file_.valid()) return;
  for (auto& [_, s] : series_) s.flush();
  const std::string xdmf = xdmf_text(fs::path(path_).filename().string());
  series_.clear();
  series_group_ = h5::Group();
  root_ = h5::Group();
  file_.close();
  fs::rename(live_path_, path_);
  if (!xdmf.empty()) write_text_atomically(xdmf_path_for(path_), xdmf);
}

}  // namespace granframe
