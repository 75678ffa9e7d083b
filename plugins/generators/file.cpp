// file: — spheres read from a text file of `x y z radius` lines (the peer kit's format).
#include "generators.hpp"

#include <granframe/hdf5.hpp>
#include <granframe/snapshot.hpp>

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace granframe::generators {

namespace {
// The particles of one snapshot of a granframe results file: /snapshots/<step>/particles.
void read_results_snapshot(const std::filesystem::path& path, const std::string& which, Context& ctx, int mat,
                           double density, double scale, bool keep_velocity, const Vec3& v0) {
  h5::File f;
  try {
    f = h5::File::open(path.string(), false);
  } catch (const std::exception& e) {
    throw UsageError(fmt::format("particles: file '{}' is not a readable HDF5 file ({})", path.string(), e.what()));
  }
  h5::Group root;
  try {
    root = f.root();
  } catch (const std::exception& e) {
    throw UsageError(fmt::format("particles: file '{}' is not a readable HDF5 file ({})", path.string(), e.what()));
  }
  if (!root.exists("snapshots")) throw UsageError(fmt::format("particles: '{}' has no /snapshots group", path.string()));
  h5::Group snaps = root.open_group("snapshots");
  auto names = snaps.children();
  if (names.empty()) throw UsageError(fmt::format("particles: '{}' has no snapshot", path.string()));
  std::string name = names.back();
  if (which != "last") {
    std::int64_t step = -1;
    std::size_t used = 0;
    try {
      step = std::stoll(which, &used);
    } catch (const std::exception&) {
    }
    if (step < 0 || used != which.size())
      throw UsageError(fmt::format("particles: snapshot: expected 'last' or a step number, found '{}'", which));
    name = snapshot_name(step);
    if (!snaps.exists(name)) throw UsageError(fmt::format("particles: '{}' has no snapshot at step {}", path.string(), which));
  }
  // A damaged or foreign file: every read error and every inconsistent size is a usage error.
  std::vector<double> x, r, v;
  try {
    h5::Group pg = snaps.open_group(name + "/particles");
    x = pg.read_double("position");
    r = pg.read_double("radius");
    v = pg.read_double("velocity");
  } catch (const std::exception& e) {
    throw UsageError(fmt::format("particles: '{}' snapshot {} cannot be read ({})", path.string(), name, e.what()));
  }
  if (x.size() != 3 * r.size() || v.size() != 3 * r.size())
    throw UsageError(fmt::format("particles: '{}' snapshot {}: position holds {} spheres, radius {}, velocity {}", path.string(),
                                 name, x.size() / 3, r.size(), v.size() / 3));
  for (std::size_t k = 0; k < r.size(); ++k)
    if (!(r[k] > 0) || !std::isfinite(r[k]) || !std::isfinite(x[3 * k]) || !std::isfinite(x[3 * k + 1]) || !std::isfinite(x[3 * k + 2]))
      throw UsageError(fmt::format("particles: '{}' snapshot {}: sphere {} has radius {} at ({}, {}, {})", path.string(), name, k,
                                   r[k], x[3 * k], x[3 * k + 1], x[3 * k + 2]));
  for (std::size_t k = 0; k < r.size(); ++k) {
    const Vec3 vel = keep_velocity ? Vec3(v[3 * k], v[3 * k + 1], v[3 * k + 2]) : v0;
    ctx.particles.add(scale * Vec3(x[3 * k], x[3 * k + 1], x[3 * k + 2]), scale * r[k], density, mat, vel);
  }
  ctx.log.info("particles: {} spheres from snapshot {} of {}", r.size(), name, path.string());
}
}  // namespace

void FileGenerator::declare(Declaration& d) {
  d.summary("Spheres from a text file, one per line: x y z radius (m), lines starting with # are comments; "
            "or from a snapshot of a granframe results file (.h5).");
  d.string("file").doc("path, relative to the scene file's folder (.h5: a granframe results file)");
  d.string("snapshot").def(std::string("last")).doc("for a results file: 'last' or the step of the snapshot to read");
  d.boolean("keep_velocity").def(false).doc("for a results file: start from the snapshot's velocities instead of `velocity`");
  d.string("material").doc("material name (from materials:)");
  d.real("scale").unit("-").def(1.0).positive().doc("factor applied to positions and radii");
  d.vec3("velocity").unit("m/s").def(Vec3::Zero()).doc("initial velocity of every sphere");
}

void FileGenerator::generate(Context& ctx) {
  std::filesystem::path path = params_.string("file");
  if (path.is_relative() && !ctx.scene_dir.empty()) path = std::filesystem::path(ctx.scene_dir) / path;
  const int mat = material_of(ctx, params_.string("material"));
  const double density = ctx.materials[mat].density, scale = params_.real("scale");
  const Vec3 v0 = params_.vec3("velocity");
  if (path.extension() == ".h5") {
    read_results_snapshot(path, params_.string("snapshot"), ctx, mat, density, scale, params_.boolean("keep_velocity"), v0);
    return;
  }
  std::ifstream in(path);
  if (!in) throw UsageError(fmt::format("particles: file '{}' cannot be opened", path.string()));
  std::string line;
  std::size_t lineno = 0, count = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream ss(line);
    double x, y, z, r;
    std::string extra;
    if (!(ss >> x >> y >> z >> r) || (ss >> extra) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) ||
        !(r > 0) || !std::isfinite(r))
      throw UsageError(fmt::format("{}:{}: expected four numbers 'x y z radius' with radius > 0, found '{}'",
                                   path.string(), lineno, line));
    ctx.particles.add(scale * Vec3(x, y, z), scale * r, density, mat, v0);
    ++count;
  }
  if (count == 0) throw UsageError(fmt::format("{}: no particle lines found", path.string()));
}

}  // namespace granframe::generators
