// The paper's reproduction in miniature (scenes/richefeu2006/reduced/, docs/reproduction.md): the
// 1000-sphere chain compact (wet assembly) -> wet (release, hold: pm ~ 0) -> confine at 100 Pa, and
// the dry branch (the pm ~ 0 packing dried and confined), checked against facts of the paper that
// fail if the physics breaks.
#include "harness.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <granframe/hdf5.hpp>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

using namespace granframe;
namespace fs = std::filesystem;

namespace {

struct ChainDir {
  fs::path path;
  ChainDir() {
    path = fs::temp_directory_path() / fmt::format("granframe_reproduction_{}", std::random_device{}());
    fs::remove_all(path);
  }
  ~ChainDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

std::string scene_text(const std::string& name) {
  const fs::path p = fs::path(GRANFRAME_SOURCE_DIR) / "scenes" / "richefeu2006" / "reduced" / (name + ".yaml");
  std::ifstream in(p);
  REQUIRE(in.good());
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Runs one scene of the chain into dir/name, resuming from dir/parent's checkpoint when given.
void run_scene(const ChainDir& dir, const std::string& name, const std::string& parent,
               const std::vector<std::string>& overrides = {}) {
  RunOptions o;
  o.output_dir = (dir.path / name).string();
  if (!parent.empty()) o.resume = (dir.path / parent / "checkpoint.h5").string();
  auto t = testing::make_sim(scene_text(name), overrides, o);
  REQUIRE((*t)->run() == kExitOk);
}

double scalar(const h5::Group& g, const std::string& name) { return g.read_double(name)[0]; }

// The observers' latest firing (the end of the scene's last stage).
struct Packing {
  h5::File file;
  h5::Group obs;
  explicit Packing(const fs::path& results) : file(h5::File::open(results.string(), false)) {
    obs = file.root().open_group("observers");
  }
  double get(const std::string& path) { return obs.read_double(path)[0]; }
  std::vector<double> vec(const std::string& path) { return obs.read_double(path); }
};

}  // namespace

TEST_CASE("reduced reproduction: pm ~ 0 self-stresses, confinement and the dry packing behave as the paper reports",
          "[reproduction][scenes][slow]") {
  // The scenes exactly as tools/reproduce --reduced runs them (about 3 minutes of CPU: about 1 s
  // of wet assembly, then 0.35 s of wet stages and 0.15 s of the dry one, all at dt = 1e-6 s).
  // One chain, then plain blocks of checks: a Catch2 SECTION would re-run the chain per section.
  ChainDir dir;
  run_scene(dir, "compact", "");
  run_scene(dir, "wet_unconfined", "compact");
  run_scene(dir, "wet_confined", "wet_unconfined");
  run_scene(dir, "dry_confined", "wet_unconfined");

  Packing dry(dir.path / "dry_confined" / "results.h5");
  Packing wet0(dir.path / "wet_unconfined" / "results.h5");
  Packing wet100(dir.path / "wet_confined" / "results.h5");
  // Scales: f0 = kappa R_max = 0.4 N/m x 1 mm; p0 = f0/<d>^2 with <d> = 1.5 mm: 177.8 Pa.
  const double f0 = 0.4 * 1e-3, p0 = f0 / (1.5e-3 * 1.5e-3);
  REQUIRE(wet0.obs.open_group("force_pdf").attr_double("f0") == Approx(f0));
  // <d> is the mean of the generated sizes (333/333/334 or a permutation), not exactly 1.5 mm.
  REQUIRE(wet0.obs.open_group("pressure_pdf").attr_double("p0") == Approx(p0).epsilon(2e-3));
  const double n = wet0.get("bonds/n_particles");
  REQUIRE(n == 1000);

  {  // the water is conserved: bridges + films = w m_s / rho_w
    // w = 0.007 of the solid mass (2700 kg/m^3, 1000 spheres, 1/3 each of 1, 1.5, 2 mm: the
    // count per size is 333/333/334 or a permutation, so compare with the file's own total).
    const double total = wet100.get("liquid/total_volume");
    CHECK(total == Approx(0.007 * 2700 * 1000 * (3.14159265 / 6) * (1 + 3.375 + 8) / 3 * 1e-9 / 1000).epsilon(0.01));
    CHECK(wet100.get("liquid/bridge_volume_sum") + wet100.get("liquid/film_volume_sum") ==
          Approx(total).epsilon(1e-9));
  }

  {  // pm ~ 0: the packing holds itself, tensile and compressive networks balance
    // Held walls, no confinement: the moment-tensor pressure is a small fraction of p0 (measured
    // 3-6 Pa, 0.02-0.03 p0), although each bond carries forces of order f0.
    const double pm = wet0.get("particle_stress/mean_pressure");
    CHECK(std::abs(pm) < 0.1 * p0);
    // Bonds: the assembly pressure p_c = 60 Pa is calibrated on the paper's z ~ 6.1 (+-0.3) on the
    // 8000-sphere set (docs/protocol.md); this set has fewer: measured 5.92-6.00 over seeds 1-3.
    // z+ and z- are predictions, held to the paper's 2.97 and 3.13 within its +-0.15 plus twice
    // the per-packing standard error (~1.5/sqrt(1000) = 0.05). Measured: 2.92 / 3.02 (seed 1).
    const double z = wet0.get("bonds/z"), zp = wet0.get("bonds/z_plus"), zm = wet0.get("bonds/z_minus");
    CHECK(z == Approx(6.1).margin(0.4));
    CHECK(zp == Approx(2.97).margin(0.25));
    CHECK(zm == Approx(3.13).margin(0.25));
  }

  {  // the tensile side is cut off at -f0 and both sides of the force pdf are exponential
    // The most tensile bond force is -kappa R with R = sqrt(Ri Rj) <= R_max, reached by two 2 mm
    // spheres just touching: >= -f0 (1 % for the damping of a separating contact), and reached.
    const double lt = wet0.get("force_pdf/largest_tensile");
    CHECK(lt >= -1.01);
    CHECK(lt < -0.9);
    // P ~ exp(-alpha |fn|/f0) on each side, fitted with error inflated by the misfit: a small
    // relative error means the side is exponential. Paper: alpha ~ 4 (+-0.5); measured 3.86
    // +- 0.38 tensile, 3.44 +- 0.15 compressive (seed 1).
    for (const char* side : {"tensile", "compressive"}) {
      const double a = wet0.get(std::string("force_pdf/decay_rate_") + side);
      const double e = wet0.get(std::string("force_pdf/decay_rate_") + side + "_error");
      INFO(side << " alpha = " << a << " +- " << e);
      CHECK(a == Approx(4.0).margin(1.0));
      CHECK(e < 0.25 * a);
    }
    // Compressive forces reach beyond f0 even without confinement: up to ~2 f0 (paper), measured
    // 1.86-1.90 over seeds 1-3.
    CHECK(wet0.get("force_pdf/largest_compressive") == Approx(2.0).margin(0.6));
  }

  {  // pm ~ 0: two percolating pressure phases, z+(p) and z-(p) cross at p = 0
    const double pos = wet0.get("phases/positive_fraction");
    CHECK(pos > 0.35);
    CHECK(pos < 0.65);
    const auto perc_pos = wet0.vec("phases/positive_percolates"), perc_neg = wet0.vec("phases/negative_percolates");
    CHECK((perc_pos[0] + perc_pos[1] + perc_pos[2]) > 0);
    CHECK((perc_neg[0] + perc_neg[1] + perc_neg[2]) > 0);
    // In every pressure bin whose centre lies beyond p0/4 and that holds at least 10 particles, the
    // dominant bond sign is the sign of p (paper Fig. 9: z- ~ 5, z+ ~ 0.5 below -p0 and the mirror
    // image above p0). The calibrated 1000-sphere packing has narrow pressures (sd ~ 0.2 p0; seed 1:
    // 50 particles at -0.38 p0, 8 at -0.62 p0), hence p0/4, and at least one such bin on each side.
    const auto c = wet0.vec("partial_pressure/zp_bin_centers"), zp = wet0.vec("partial_pressure/z_plus_of_p"),
               zm = wet0.vec("partial_pressure/z_minus_of_p"), np = wet0.vec("partial_pressure/n_of_p");
    int negative_bins = 0, positive_bins = 0;
    for (std::size_t k = 0; k < c.size(); ++k) {
      if (np[k] < 10 || std::abs(c[k]) < 0.25) continue;
      INFO("p/p0 = " << c[k] << ": z+ = " << zp[k] << ", z- = " << zm[k]);
      CHECK((c[k] > 0 ? zp[k] > zm[k] : zm[k] > zp[k]));
      ++(c[k] > 0 ? positive_bins : negative_bins);
    }
    CHECK(negative_bins >= 1);
    CHECK(positive_bins >= 1);
  }

  {  // confinement at 100 Pa turns tensile bonds into compressive ones
    // The servo holds 100 Pa; the moment-tensor pressure follows within a few % once settled.
    CHECK(wet100.get("particle_stress/mean_pressure") == Approx(100).epsilon(0.05));
    // Paper: z+ 2.97 -> 4.85, z- 3.13 -> 0.85. Here required: both move by > 0.3 (~6 sigma);
    // measured 2.92 -> 3.58 and 3.02 -> 2.33 (seed 1): the loose wet packing barely compacts under a
    // pressure below p0 (docs/reproduction.md says what is left open).
    CHECK(wet100.get("bonds/z_plus") - wet0.get("bonds/z_plus") > 0.3);
    CHECK(wet0.get("bonds/z_minus") - wet100.get("bonds/z_minus") > 0.3);
    CHECK(wet100.get("force_pdf/largest_tensile") >= -1.01);
    // The negative-pressure phase shrinks: fewer than 40 % of the particles (paper: a minority
    // in isolated sites and small clusters).
    CHECK(wet100.get("phases/negative_fraction") < 0.4);
  }

  {  // the dry packing at 100 Pa has no tensile bond and the same pressure
    CHECK(dry.get("particle_stress/mean_pressure") == Approx(100).epsilon(0.03));
    // Without bridges the only attraction is the damping of a separating overlap: a handful at most
    // (the dried loose packing collapses to nu ~ 0.6 within the stage; measured 0.00-0.01).
    CHECK(dry.get("bonds/z_minus") < 0.03);
    // (NaN when there is no tensile bond at all.)
    CHECK_FALSE(dry.get("force_pdf/largest_tensile") < -0.05);
    // Fewer bonds than the wet packing at the same pressure: cohesion holds open contacts.
    CHECK(dry.get("bonds/z") < wet100.get("bonds/z") - 1.0);
    const double a = dry.get("force_pdf/decay_rate_compressive");
    CHECK(a > 0.3);
    CHECK(a < 5.0);
  }
}
