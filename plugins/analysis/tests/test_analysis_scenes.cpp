// The analysis observers through real runs: results written to HDF5 and read back, compared with
// what the test computes itself from the final state (positions, contact forces, wall forces).
#include "harness.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <granframe/hdf5.hpp>

#include <atomic>
#include <cctype>
#include <cstdlib>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>

#include <sys/wait.h>

using namespace granframe;
namespace fs = std::filesystem;

namespace {

constexpr double kPi = std::numbers::pi;

// A results folder unique to this process and call, removed afterwards.
struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& tag) {
    static std::atomic<int> counter{0};
    path = fs::temp_directory_path() /
           fmt::format("granframe_analysis_{}_{}_{}", tag, std::random_device{}(), counter++);
    fs::remove_all(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

std::unique_ptr<testing::TestSim> run_to_file(const std::string& yaml, const TempDir& dir) {
  RunOptions o;
  o.output_dir = dir.path.string();
  auto t = testing::make_sim(yaml, {}, o);
  REQUIRE((*t)->run() == kExitOk);
  return t;
}

double sum(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s;
}

std::string slurp_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const char* kObservers = R"(observers:
  - {type: bonds, at: end}
  - {type: force_pdf, at: end}
  - {type: connectivity, at: end}
  - {type: particle_stress, at: end}
  - {type: particle_stress, name: stress_rw, contact_point: radius_weighted, at: end}
  - {type: pressure_pdf, at: end}
  - {type: partial_pressure, at: end}
  - {type: phases, at: end}
  - {type: slice, at: end}
  - {type: self_stress, at: end}
)";

// n^3 spheres on a jittered cubic lattice of spacing a, radii uniform in [rmin, rmax]: many overlaps.
std::string jittered_lattice(int n, double a, double rmin, double rmax, double jitter, Vec3 origin, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1), r(rmin, rmax);
  std::string s = "particles:\n";
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const Vec3 p = origin + a * Vec3(x + 0.5, y + 0.5, z + 0.5) + jitter * Vec3(u(rng), u(rng), u(rng));
        s += fmt::format("  - add: {{position: [{:.17g}, {:.17g}, {:.17g}], radius: {:.17g}}}\n", p[0], p[1], p[2], r(rng));
      }
  return s;
}

// What `granframe analyze` does: the scene's state rebuilt from the last snapshot of live_path,
// its observers run on it, their groups written to post_path.
void analyze_last_snapshot(const std::string& yaml, const std::string& live_path, const std::string& post_path) {
  RunOptions ro;
  ro.write_output = false;
  auto t = testing::make_sim(yaml, {}, ro, false);
  auto live = h5::File::open(live_path, false);
  auto snaps = live.root().open_group("snapshots");
  auto snap = snaps.open_group(snaps.children().back());
  (*t)->build_from_snapshot(snap);
  Results post(post_path);
  (*t)->analyze(post, {});
  post.close();
}

// 125 spheres on a jittered cubic lattice, periodic, each overlapping its six axis neighbours,
// with friction: 3 force components on ~3 contacts per sphere against 6 equations, so the
// contact forces have a large self-equilibrated part. self_stress and a snapshot at the end.
std::string hyperstatic_packing() {
  return std::string(R"(
granframe: 1
materials: {glass: {density: 2700}}
domain: {box: [[0, 0, 0], [0.005, 0.005, 0.005]], periodic: [true, true, true]}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: friction/viscous_coulomb, gamma_t: 1.0, mu: 0.4}
run: {steps: 20}
)") + jittered_lattice(5, 0.001, 5.3e-4, 5.7e-4, 2e-5, Vec3::Zero(), 13) +
         "observers:\n  - {type: self_stress, at: end}\n  - {type: snapshot, at: end}\n";
}

}  // namespace

TEST_CASE("isolated overlapping pair: pressures kn delta (R - delta/2) 2/(3V) written to and read from HDF5",
          "[analysis][scenes]") {
  // Two fixed 0.5 mm spheres overlapping by delta: F = kn delta (no damping, no motion). Each
  // has M = -F (R - delta/2) n (x) n; with nu = 2 v_s / V, V_i = v_s / nu = V/2, so
  // p_i = F (R - delta/2) / (3 V_i) = 2 F (R - delta/2) / (3 V), and the mean pressure is the same.
  const double R = 5e-4, delta = 1e-5, kn = 1000, V = std::pow(0.004, 3);
  TempDir dir("pair");
  auto t = run_to_file(fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
particles:
  - add: {{position: [{x0}, 0, 0], radius: {R}, fixed: true}}
  - add: {{position: [{x1}, 0, 0], radius: {R}, fixed: true}}
domain: {{box: [[-0.002, -0.002, -0.002], [0.002, 0.002, 0.002]]}}
integrator: {{type: velocity_verlet, dt: 1.0e-6}}
interactions:
  - {{type: elastic/linear, kn: {kn}}}
run: {{steps: 3}}
)", fmt::arg("x0", -(R - delta / 2)), fmt::arg("x1", R - delta / 2), fmt::arg("R", R), fmt::arg("kn", kn)) + kObservers, dir);
  auto f = h5::File::open((dir.path / "results.h5").string(), false);
  auto root = f.root();
  auto ps = root.open_group("observers/particle_stress");
  const double expected = 2 * kn * delta * (R - delta / 2) / (3 * V);
  const auto p = ps.read_double("pressure");
  REQUIRE(p.size() == 2);
  CHECK(p[0] == Approx(expected).epsilon(1e-9));
  CHECK(p[1] == Approx(expected).epsilon(1e-9));
  CHECK(ps.read_double("mean_pressure")[0] == Approx(expected).epsilon(1e-9));
  CHECK(ps.read_int64("id") == std::vector<std::int64_t>{0, 1});
  CHECK(ps.dataset_attr_string("pressure", "unit") == "Pa");
  CHECK(ps.dims("stress") == h5::Dims{2, 3, 3});
  CHECK(ps.attr_string("observer_type") == "particle_stress");
  // The firing's history copy under <step>/.
  CHECK(ps.read_double("0000000003/pressure") == p);
  auto bonds = root.open_group("observers/bonds");
  CHECK(bonds.read_double("z")[0] == 1.0);
  CHECK(bonds.read_double("z_plus")[0] == 1.0);
  CHECK(bonds.read_int64("n_compressive")[0] == 1);
  CHECK(bonds.read_int64("n_tensile")[0] == 0);
  // Dry scene, no f0 given: the scale is the mean compressive force, and the file says so.
  auto pdf = root.open_group("observers/force_pdf");
  CHECK(pdf.attr_double("f0") == Approx(kn * delta));
  CHECK(pdf.attr_string("f0_source").find("mean compressive") != std::string::npos);
}

TEST_CASE("periodic packing with overlaps: mean stress equals the virial, and the statistics' identities hold",
          "[analysis][scenes]") {
  // 64 polydisperse spheres on a jittered lattice in a periodic box, 300 steps of damped motion.
  // The observers' mean stress must equal (1/V) sum over contacts of f_i (x) (x_j - x_i),
  // computed here from minimum-image positions and the kernel's contact forces.
  TempDir dir("periodic");
  const double L = 0.004;
  auto t = run_to_file(std::string(R"(
granframe: 1
materials: {glass: {density: 2700}}
domain: {box: [[0, 0, 0], [0.004, 0.004, 0.004]], periodic: [true, true, true]}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: damping/normal_viscous, alpha_n: 0.3}
run: {steps: 300}
)") + jittered_lattice(4, 0.001, 4.2e-4, 5.6e-4, 5e-5, Vec3::Zero(), 7) + kObservers, dir);
  auto& sim = **t;
  const auto& pos = sim.particles().position;
  const auto& tab = sim.pairs();
  Mat3 virial = Mat3::Zero();
  std::size_t active = 0;
  for (std::size_t c = 0; c < tab.size(); ++c) {
    active += tab.active[c];
    const Vec3 f = -tab.normal_force(c) * tab.normal[c] + tab.ft[c];
    virial += f * sim.domain().minimum_image(pos[tab.j[c]] - pos[tab.i[c]]).transpose();
  }
  virial /= L * L * L;
  REQUIRE(active > 50);  // a real packing, not a gas

  auto f = h5::File::open((dir.path / "results.h5").string(), false);
  auto obs = f.root().open_group("observers");
  for (const char* name : {"particle_stress", "stress_rw"}) {
    const auto m = obs.read_double(std::string(name) + "/mean_stress");
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) CHECK(m[3 * a + b] == Approx(virial(a, b)).margin(1e-9 * virial.norm()));
  }
  // Periodic: the measurement box is the domain box.
  CHECK(obs.read_double("particle_stress/volume")[0] == Approx(L * L * L));

  // z = z+ + z-, and each bond counted once for each of its two particles.
  const double n = 64;
  const double zp = obs.read_double("bonds/z_plus")[0], zm = obs.read_double("bonds/z_minus")[0];
  const auto nc = obs.read_int64("bonds/n_compressive")[0], nt = obs.read_int64("bonds/n_tensile")[0];
  const auto nz = obs.read_int64("bonds/n_zero")[0];
  CHECK(obs.read_double("bonds/z")[0] == Approx(zp + zm));
  CHECK(zp * n == Approx(2.0 * nc));
  CHECK(zm * n == Approx(2.0 * nt));
  CHECK(std::size_t(nc + nt + nz) == active);

  // Sum rho = 1; sum p(k+, k-) = mean particle pressure = mean of the per-particle pressures.
  CHECK(sum(obs.read_double("connectivity/rho")) == Approx(1.0).epsilon(1e-12));
  const auto pressure = obs.read_double("particle_stress/pressure");
  const double mean_p = sum(pressure) / n;
  CHECK(sum(obs.read_double("partial_pressure/p")) == Approx(mean_p).epsilon(1e-9));
  CHECK(obs.read_double("partial_pressure/mean_particle_pressure")[0] == Approx(mean_p).epsilon(1e-9));

  // The pdfs integrate to 1.
  for (const char* pdf : {"force_pdf", "pressure_pdf"}) {
    auto g = obs.open_group(pdf);
    CHECK(sum(g.read_double("density")) * g.attr_double("bin_width") == Approx(1.0).epsilon(1e-12));
  }
  CHECK(obs.read_int64("force_pdf/n_samples")[0] == nc + nt);

  // Every particle is in exactly one phase or has zero pressure.
  const auto phase = obs.read_int64("phases/phase");
  const auto np = obs.read_int64("phases/positive_n_particles")[0], nn = obs.read_int64("phases/negative_n_particles")[0];
  std::int64_t zero = 0;
  for (auto ph : phase) zero += ph == 0;
  CHECK(np + nn + zero == 64);
  CHECK(sum(obs.read_double("slice/bond_force")) != 0.0);
}

TEST_CASE("packing between six fixed walls at rest: the mean stress equals the wall stress", "[analysis][scenes]") {
  // 27 spheres of 1 mm, squeezed on a lattice of 0.985 mm between fixed frictionless walls that
  // overlap the outer layer, relax with damping until at rest. Then sum_i M_i / V must equal
  // the force on each wall over its area, as the kernel accumulates them (domain.walls[w].force,
  // wall.area from boundary/wall_box). With radius-weighted contact points on the wall planes
  // the identity is exact at equilibrium; 1e-4 allows for what motion is left. Midpoint
  // contact points sit delta/2 inside the walls: off by ~delta/L, well under 2 %.
  TempDir dir("walls");
  const double a = 0.985e-3, side = 3 * a;
  auto t = run_to_file(fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
domain: {{box: [[0, 0, 0], [{s}, {s}, {s}]]}}
integrator: {{type: velocity_verlet, dt: 1.0e-6}}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {{type: damping/normal_viscous, alpha_n: 0.8}}
boundaries:
  - {{type: boundary/wall_box, mode: fixed}}
run: {{time: 0.03}}
)", fmt::arg("s", side)) + jittered_lattice(3, a, 4.85e-4, 5.15e-4, 2e-5, Vec3::Zero(), 3) + kObservers, dir);
  auto& sim = **t;
  REQUIRE(sim.domain().walls.size() == 6);
  CHECK(sim.kinetic_energy() < 1e-12);
  // Wall stress per axis from the kernel's wall forces: |F . n| / A, averaged over the two walls.
  Vec3 wall_stress = Vec3::Zero();
  for (const Wall& w : sim.domain().walls) {
    int axis = 0;
    w.normal.cwiseAbs().maxCoeff(&axis);
    wall_stress[axis] += 0.5 * (-w.force.dot(w.normal)) / w.area;
  }
  REQUIRE(wall_stress.minCoeff() > 1.0);  // the walls are pushed, by several Pa

  auto f = h5::File::open((dir.path / "results.h5").string(), false);
  auto obs = f.root().open_group("observers");
  const auto rw = obs.read_double("stress_rw/mean_stress");
  const auto mid = obs.read_double("particle_stress/mean_stress");
  const auto box = obs.read_double("particle_stress/box");
  CHECK(obs.read_double("particle_stress/volume")[0] == Approx(side * side * side).epsilon(1e-9));
  for (int a3 = 0; a3 < 3; ++a3) {
    INFO("axis " << a3);
    CHECK(-rw[4 * a3] == Approx(wall_stress[a3]).epsilon(1e-4));
    CHECK(-mid[4 * a3] == Approx(wall_stress[a3]).epsilon(0.02));
    CHECK(obs.read_double("particle_stress/wall_normal_stress")[a3] == Approx(wall_stress[a3]).epsilon(1e-6));
    CHECK(box[a3] == Approx(0.0).margin(1e-12));
    CHECK(box[3 + a3] == Approx(side));
  }
  // The packing is confined: everything is compressive, every particle has positive pressure,
  // and the positive phase spans the box in every direction.
  CHECK(obs.read_int64("bonds/n_tensile")[0] == 0);
  CHECK(obs.read_int64("phases/positive_percolates") == std::vector<std::int64_t>{1, 1, 1});
}

TEST_CASE("the observers give the same results on a state rebuilt from a snapshot (granframe analyze)",
          "[analysis][scenes]") {
  // The observers must compute everything from the Context: a state rebuilt from the snapshot
  // (no periodic image shifts, forces as saved) must give the same datasets as the live run.
  TempDir dir("analyze");
  const std::string yaml = std::string(R"(
granframe: 1
materials: {glass: {density: 2700}}
domain: {box: [[0, 0, 0], [0.004, 0.004, 0.004]], periodic: [true, true, false]}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: damping/normal_viscous, alpha_n: 0.3}
boundaries:
  - {type: boundary/plane, point: [0, 0, 0], normal: [0, 0, 1]}
  - {type: boundary/plane, point: [0, 0, 0.004], normal: [0, 0, -1]}
run: {steps: 200}
)") + jittered_lattice(4, 0.001, 4.2e-4, 5.6e-4, 5e-5, Vec3::Zero(), 11) + kObservers + "  - {type: snapshot, at: end}\n";
  run_to_file(yaml, dir);
  const std::string live_path = (dir.path / "results.h5").string(), post_path = (dir.path / "analyzed.h5").string();
  analyze_last_snapshot(yaml, live_path, post_path);
  auto live = h5::File::open(live_path, false);
  auto post = h5::File::open(post_path, false);
  auto lo = live.root().open_group("observers"), po = post.root().open_group("observers");
  std::size_t compared = 0;
  for (const auto& name : lo.children()) {
    // self_stress's self part is round-off here (a packing without states of self-stress): the
    // dedicated test below compares it on a hyperstatic packing, to the solver's tolerance.
    if (name == "snapshot" || name == "self_stress") continue;
    auto lg = lo.open_group(name), pg = po.open_group(name);
    for (const auto& d : lg.children()) {
      if (d.size() == 10 && std::isdigit(static_cast<unsigned char>(d[0]))) continue;  // history subgroups
      INFO(name << "/" << d);
      const auto a = lg.read_double(d), b = pg.read_double(d);
      REQUIRE(a.size() == b.size());
      double scale = 0;
      for (double x : a) scale = std::max(scale, std::abs(x));
      for (std::size_t k = 0; k < a.size(); ++k) {
        if (std::isnan(a[k])) CHECK(std::isnan(b[k]));
        else CHECK(b[k] == Approx(a[k]).margin(1e-9 * scale));
      }
      ++compared;
    }
  }
  CHECK(compared > 80);
}

TEST_CASE("self_stress: the split written by a run and by analyze on its snapshot agree (a hyperstatic packing)",
          "[analysis][scenes][self_stress]") {
  TempDir dir("self_stress");
  const std::string yaml = hyperstatic_packing();
  run_to_file(yaml, dir);
  const std::string live_path = (dir.path / "results.h5").string(), post_path = (dir.path / "analyzed.h5").string();
  analyze_last_snapshot(yaml, live_path, post_path);
  auto live = h5::File::open(live_path, false);
  auto post = h5::File::open(post_path, false);
  auto lg = live.root().open_group("observers/self_stress"), pg = post.root().open_group("observers/self_stress");
  // The fixed names of docs/interface.md.
  const auto i = lg.read_int64("i"), j = lg.read_int64("j");
  REQUIRE(i.size() > 250);
  CHECK(lg.read_int64("id").size() == 125);
  const auto fl = lg.read_double("force_load"), fs = lg.read_double("force_self");
  REQUIRE(fl.size() == 3 * i.size());
  const double share = lg.read_double("self_share")[0];
  CHECK(share > 0.1);
  CHECK(lg.read_double("residual")[0] < 1e-9);
  CHECK(i == pg.read_int64("i"));
  CHECK(j == pg.read_int64("j"));
  double scale = 0;
  for (std::size_t k = 0; k < fl.size(); ++k) scale = std::max(scale, std::abs(fl[k] + fs[k]));
  for (const char* name : {"force_load", "force_self", "pressure_load", "pressure_self"}) {
    INFO(name);
    const auto a = lg.read_double(name), b = pg.read_double(name);
    REQUIRE(a.size() == b.size());
    double amax = 0;
    for (double x : a) amax = std::max(amax, std::abs(x));
    for (std::size_t k = 0; k < a.size(); ++k) CHECK(b[k] == Approx(a[k]).margin(1e-7 * amax));
  }
  CHECK(pg.read_double("self_share")[0] == Approx(share).epsilon(1e-7));
}

TEST_CASE("tools/plot_results.py makes the figures from a results file", "[analysis][scenes][tools]") {
  // The figures are drawn only from what the observers wrote; an interpreter without numpy,
  // h5py and matplotlib makes the tool exit with status 2 and a message, and this test skip.
  TempDir dir("plot");
  run_to_file(std::string(R"(
granframe: 1
materials: {glass: {density: 2700}}
domain: {box: [[0, 0, 0], [0.004, 0.004, 0.004]], periodic: [true, true, true]}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
run: {steps: 20}
)") + jittered_lattice(4, 0.001, 4.2e-4, 5.6e-4, 5e-5, Vec3::Zero(), 5) + kObservers, dir);
  const fs::path figures = dir.path / "figures";
  const std::string cmd = fmt::format("python3 {}/tools/plot_results.py {} -o {} > {} 2>&1", GRANFRAME_SOURCE_DIR,
                                      (dir.path / "results.h5").string(), figures.string(), (dir.path / "log.txt").string());
  const int status = std::system(cmd.c_str());
  // Status 2 is also argparse's usage error: only the tool's own missing-module message skips.
  const std::string log = slurp_text(dir.path / "log.txt");
  if (WIFEXITED(status) && WEXITSTATUS(status) == 2 && log.find("missing Python module(s)") != std::string::npos) {
    WARN("SKIPPED: plot_results.py could not find numpy/h5py/matplotlib, figures not checked:\n" << log);
    return;
  }
  INFO(log);
  REQUIRE(status == 0);
  for (const char* name : {"force_pdf", "pressure_pdf", "connectivity_map", "connectivity_bars", "partial_pressure_map",
                           "z_of_p", "force_network", "pressure_sign_map", "pressure_vs_mean_map", "local_patterns",
                           "cluster_sizes"}) {
    INFO(name);
    const fs::path png = figures / (std::string("analysis_") + name + ".png");
    REQUIRE(fs::exists(png));
    CHECK(fs::file_size(png) > 5000);
  }
}

TEST_CASE("tools/self_stress_report makes its table and figures from a reproduction's run directory",
          "[analysis][scenes][tools][self_stress]") {
  // One run stands for the three states of one seed: the table's self_share must be the one the
  // observer wrote into the run, and every figure must be made.
  if (std::system("/usr/bin/python3 -c 'import numpy, h5py, matplotlib' > /dev/null 2>&1") != 0) {
    WARN("/usr/bin/python3 lacks numpy/h5py/matplotlib: tools/self_stress_report not checked");
    return;
  }
  TempDir dir("report");
  run_to_file(hyperstatic_packing(), dir);
  const fs::path runs = dir.path / "runs";
  for (const char* state : {"wet_unconfined", "wet_confined", "dry_confined"}) {
    fs::create_directories(runs / "seed-1" / state);
    fs::copy_file(dir.path / "results.h5", runs / "seed-1" / state / "results.h5");
  }
  const fs::path figures = dir.path / "figures", table = dir.path / "table.md";
  const std::string cmd =
      fmt::format("{}/tools/self_stress_report {} --granframe {} -o {} --markdown {} > {} 2>&1", GRANFRAME_SOURCE_DIR,
                  runs.string(), GRANFRAME_EXE, figures.string(), table.string(), (dir.path / "log.txt").string());
  REQUIRE(std::system(cmd.c_str()) == 0);
  for (const char* name : {"fn_pdf", "pressure_pdf", "partial_pressure", "by_size", "persistence"}) {
    INFO(name);
    const fs::path png = figures / (std::string("self_stress_") + name + ".png");
    REQUIRE(fs::exists(png));
    CHECK(fs::file_size(png) > 5000);
  }
  std::ifstream in(table);
  std::stringstream text;
  text << in.rdbuf();
  auto f = h5::File::open((dir.path / "results.h5").string(), false);
  const double share = f.root().open_group("observers/self_stress").read_double("self_share")[0];
  const std::string cell = fmt::format("| {:.3g} |", share);
  INFO(text.str());
  CHECK(text.str().find("self_share = \\|f_self\\| / \\|f\\|, all contacts " + cell) != std::string::npos);
  // pm = 0 -> 100 Pa: the same run twice, so every contact is kept and fn_self correlates at 1.
  CHECK(text.str().find("| – | 1; 1; 1; 1 | – |") != std::string::npos);
}
