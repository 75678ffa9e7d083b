// liquid/homogeneous: the initial distribution solves its fixed point (checked by brute force
// over all pairs), a ruptured bridge's liquid goes where the options say, a new contact of a
// sphere whose only liquid is its film takes the whole film, distribute_at: action keeps a dry
// stage dry, and the conservation check stops a run whose liquid no longer adds up (new
// contacts between spheres holding bridges: test_liquid_formation.cpp).
#include "harness.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>

using namespace granframe;
using testing::films;
using testing::liquid_series;

namespace {

std::span<double> bridges(Simulation& sim) { return sim.pairs().state(sim.pairs().find_state("bridge_volume")); }

double bridge_between(Simulation& sim, GlobalId a, GlobalId b) {
  auto& t = sim.pairs();
  for (std::size_t c = 0; c < t.size(); ++c)
    if ((t.key_i[c] == a && t.key_j[c] == b) || (t.key_i[c] == b && t.key_j[c] == a)) return bridges(sim)[c];
  return 0.0;
}

}  // namespace

TEST_CASE("the initial bridges are the largest self-consistent set: Vb = Vw / Nb(delta_max(Vb))", "[laws][liquid]") {
  // Definition checked by brute force over every pair (independent of the plugin's search):
  // with Vb = Vw/Nb, (a) every bridged pair has gap <= delta_max(Vb) (no bridge born ruptured),
  // (b) every pair with gap <= delta_max(Vw/(Nb+1)) is bridged (one more bond would still fit
  // only if its gap were within the smaller volume's reach), (c) all bridges hold Vb and
  // sum to Vw = w sum(m)/rho_w. delta_max is the law's: Richefeu (1 + theta/2) V^(1/3) or
  // Willett R'(1 + theta/2)((V/R'^3)^(1/3) + 0.1 (V/R'^3)^(2/3)), R' = 2RiRj/(Ri+Rj).
  for (const std::string law : {"richefeu", "willett"}) {
    DYNAMIC_SECTION(law) {
      const double theta = 0.2;
      auto t = testing::make_sim(fmt::format(R"(
granframe: 1
seed: 7
materials: {{glass: {{density: 2700}}}}
particles:
  - {{generate: random, count: 300, diameters: [0.001, 0.0015, 0.002], material: glass,
     region: {{box: [[0, 0, 0], [0.014, 0.014, 0.014]]}}}}
integrator: {{type: velocity_verlet, dt: 1.0e-6}}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {{type: capillary/{law}, kappa: 0.4, contact_angle: {theta}}}
liquid: {{type: liquid/homogeneous, water_content: 0.002}}
run: {{steps: 1}}
)", fmt::arg("law", law), fmt::arg("theta", theta)));
      auto& sim = **t;
      auto& p = sim.particles();
      auto rupture = [&](double v, double ri, double rj) {
        if (law == "richefeu") return (1 + theta / 2) * std::cbrt(v);
        const double R = 2 * ri * rj / (ri + rj), vs = v / (R * R * R);
        return R * (1 + theta / 2) * (std::cbrt(vs) + 0.1 * std::cbrt(vs) * std::cbrt(vs));
      };
      double mass = 0;
      for (std::size_t i = 0; i < p.size(); ++i) mass += p.mass[i];
      const double water = 0.002 * mass / 1000;
      const auto s = liquid_series(sim);
      const double nb = s.at("n_bridges");
      REQUIRE(nb > 50);
      const double vb = water / nb;
      CHECK(s.at("bridge_volume_sum") == Approx(water).epsilon(1e-13));
      CHECK(s.at("liquid_total") == Approx(water).epsilon(1e-13));
      CHECK(s.at("film_volume_sum") == 0.0);
      for (double v : bridges(sim))
        if (v > 0) REQUIRE(v == Approx(vb).epsilon(1e-13));
      std::map<std::pair<GlobalId, GlobalId>, double> bridged;
      for (std::size_t c = 0; c < sim.pairs().size(); ++c)
        bridged[{sim.pairs().key_i[c], sim.pairs().key_j[c]}] = bridges(sim)[c];
      int checked = 0;
      for (std::size_t i = 0; i < p.size(); ++i)
        for (std::size_t j = i + 1; j < p.size(); ++j) {
          const double gap = (p.position[i] - p.position[j]).norm() - p.radius[i] - p.radius[j];
          const auto key = std::minmax(p.id[i], p.id[j]);
          const auto it = bridged.find({key.first, key.second});
          const double v = it == bridged.end() ? 0.0 : it->second;
          if (v > 0) REQUIRE(gap <= rupture(vb, p.radius[i], p.radius[j]));
          if (gap <= rupture(water / (nb + 1), p.radius[i], p.radius[j])) REQUIRE(v > 0);
          ++checked;
        }
      CHECK(checked == 300 * 299 / 2);
    }
  }
}

namespace {

// Star: B (r 0.5 mm) bridged to A1 (0.4 mm, on -x), A2 (0.6 mm, on +y) and C (0.3 mm, on +x);
// C leaves along +x at 0.05 m/s and later meets D (0.5 mm, dry); G runs into H, both dry.
// All spheres are fixed: geometry is imposed, only the liquid moves. Ids follow the listing:
// B, A1, A2, C, D, G, H; with b_after_a, A1, A2, B, C, D, G, H.
std::unique_ptr<testing::TestSim> star(const std::string& liquid_options, bool b_after_a = false) {
  const std::string b = "  - add: {position: [0, 0, 0], radius: 0.0005, fixed: true}\n";
  const std::string a = "  - add: {position: [-0.0009, 0, 0], radius: 0.0004, fixed: true}\n"
                        "  - add: {position: [0, 0.0011, 0], radius: 0.0006, fixed: true}\n";
  return testing::make_sim(fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
particles:
{first}  - add: {{position: [0.0008, 0, 0], radius: 0.0003, velocity: [0.05, 0, 0], fixed: true}}
  - add: {{position: [0.00175, 0, 0], radius: 0.0005, fixed: true}}
  - add: {{position: [0, -0.004, 0], radius: 0.0005, velocity: [0.05, 0, 0], fixed: true}}
  - add: {{position: [0.00112, -0.004, 0], radius: 0.0005, fixed: true}}
integrator: {{type: velocity_verlet, dt: 1.0e-6}}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {{type: capillary/richefeu, kappa: 0.4}}
liquid: {{type: liquid/homogeneous, bridge_volume: 1.0e-12{opts}}}
run: {{steps: 1}}
)", fmt::arg("opts", liquid_options), fmt::arg("first", b_after_a ? a + b : b + a)));
}

struct StarOutcome {
  double ba1, ba2, film_b, film_c, cd_after_touch, film_c_after_touch, gh_after_touch;
};

StarOutcome run_star(const std::string& options) {
  auto t = star(options);
  auto& sim = **t;
  auto& p = sim.particles();
  REQUIRE(liquid_series(sim).at("n_bridges") == 3);  // B-A1, B-A2, B-C
  // C's bridge to B ruptures at gap 1e-4 m (t = 2 ms); G touches H at 2.4 ms, C touches D at 3 ms
  // (the runs stop at 3.5 ms, before the imposed motions push any overlap past 0.1 radius).
  StarOutcome o{};
  for (int s = 0; s < 2500; ++s) sim.step();
  REQUIRE(bridge_between(sim, 0, 3) == 0.0);
  o.ba1 = bridge_between(sim, 0, 1);
  o.ba2 = bridge_between(sim, 0, 2);
  o.film_b = films(sim)[p.local(0)];
  o.film_c = films(sim)[p.local(3)];
  for (int s = 0; s < 1000; ++s) sim.step();
  o.cd_after_touch = bridge_between(sim, 3, 4);
  o.film_c_after_touch = films(sim)[p.local(3)];
  REQUIRE((p.position[p.local(6)] - p.position[p.local(5)]).norm() < 0.001);  // G and H do touch
  o.gh_after_touch = bridge_between(sim, 5, 6);
  const auto series = liquid_series(sim);
  CHECK(series.at("bridge_volume_sum") + series.at("film_volume_sum") == Approx(3e-12).epsilon(1e-14));
  CHECK(series.at("liquid_ruptures") == 1);
  CHECK(series.at("liquid_formations") == 1);
  return o;
}

}  // namespace

TEST_CASE("a ruptured bridge's liquid goes to its spheres and on to their remaining bridges", "[laws][liquid]") {
  const double V = 1e-12, rb = 0.5, rc = 0.3, ra1 = 0.4, ra2 = 0.6;
  SECTION("default: split by radii, spread equally") {
    // B gets V rb/(rb + rc) = 0.625 V and shares it equally between its two other bridges;
    // C has no bridge left: its 0.375 V becomes a film.
    const auto o = run_star("");
    CHECK(o.ba1 == Approx(V + 0.5 * V * rb / (rb + rc)).epsilon(1e-14));
    CHECK(o.ba2 == Approx(V + 0.5 * V * rb / (rb + rc)).epsilon(1e-14));
    CHECK(o.film_b == 0.0);
    CHECK(o.film_c == Approx(V * rc / (rb + rc)).epsilon(1e-14));
    // C then touches the dry D: the new bridge takes C's whole film; G and H, both dry, form none.
    CHECK(o.cd_after_touch == Approx(V * rc / (rb + rc)).epsilon(1e-14));
    CHECK(o.film_c_after_touch == 0.0);
    CHECK(o.gh_after_touch == 0.0);
  }
  SECTION("rupture_spread: partner_radius") {
    const auto o = run_star(", rupture_spread: partner_radius");
    const double share = V * rb / (rb + rc);
    CHECK(o.ba1 == Approx(V + share * ra1 / (ra1 + ra2)).epsilon(1e-14));
    CHECK(o.ba2 == Approx(V + share * ra2 / (ra1 + ra2)).epsilon(1e-14));
  }
  SECTION("rupture_split: equal") {
    const auto o = run_star(", rupture_split: equal");
    CHECK(o.ba1 == Approx(V + 0.25 * V).epsilon(1e-14));
    CHECK(o.film_c == Approx(0.5 * V).epsilon(1e-14));
  }
}

// The same star with B listed after A1 and A2: its bridges to them are rows that name it as j
// (keys are ordered by id), so its share must reach rows from either side.
TEST_CASE("a ruptured bridge's liquid reaches the remaining bridges that name the sphere as j", "[laws][liquid]") {
  const double V = 1e-12, rb = 0.5, rc = 0.3;
  auto t = star("", true);
  auto& sim = **t;
  REQUIRE(liquid_series(sim).at("n_bridges") == 3);  // A1-B, A2-B, B-C
  for (int s = 0; s < 2500; ++s) sim.step();
  REQUIRE(bridge_between(sim, 2, 3) == 0.0);
  CHECK(bridge_between(sim, 0, 2) == Approx(V + 0.5 * V * rb / (rb + rc)).epsilon(1e-14));
  CHECK(bridge_between(sim, 1, 2) == Approx(V + 0.5 * V * rb / (rb + rc)).epsilon(1e-14));
  CHECK(films(sim)[sim.particles().local(2)] == 0.0);
  CHECK(films(sim)[sim.particles().local(3)] == Approx(V * rc / (rb + rc)).epsilon(1e-14));
}

TEST_CASE("distribute_at: action keeps the stages before liquid.distribute dry", "[laws][liquid][stages]") {
  auto t = testing::make_sim(R"(
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005}
  - add: {position: [0.00105, 0, 0], radius: 0.0005}
integrator: {type: velocity_verlet, dt: 1.0e-7}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: capillary/richefeu, kappa: 0.4}
liquid: {type: liquid/homogeneous, water_content: 0.01, distribute_at: action}
stages:
  - {name: dry, until: {steps: 10}}
  - {name: wet, actions: [liquid.distribute], until: {steps: 10}}
)");
  auto& sim = **t;
  std::vector<double> at_stage_end;
  sim.context().events.subscribe("stage_end", [&](const Event&) { at_stage_end.push_back(liquid_series(sim).at("n_bridges")); });
  REQUIRE(sim.run_stages() == 0);
  REQUIRE(at_stage_end.size() == 2);
  CHECK(at_stage_end[0] == 0);
  CHECK(at_stage_end[1] == 1);
  // The one pair within reach takes all the water: w sum(m) / rho_w.
  const double m = 2700 * 4.0 / 3.0 * std::numbers::pi * std::pow(0.0005, 3);
  CHECK(liquid_series(sim).at("bridge_volume_sum") == Approx(0.01 * 2 * m / 1000).epsilon(1e-13));
}

TEST_CASE("the liquid observer writes the budget under /observers/liquid/", "[laws][liquid]") {
  // Two touching 1 mm spheres with one 1 nL bridge, pulled apart: at the end the bridge has
  // ruptured and its volume sits in the two films.
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "granframe_liquid_observer";
  std::filesystem::remove_all(dir);
  RunOptions o;
  o.output_dir = dir.string();
  auto t = testing::make_sim(R"(
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005, velocity: [-0.05, 0, 0], fixed: true}
  - add: {position: [0.001, 0, 0], radius: 0.0005, velocity: [0.05, 0, 0], fixed: true}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: capillary/richefeu, kappa: 0.4}
liquid: {type: liquid/homogeneous, bridge_volume: 1.0e-12}
observers:
  - {type: liquid, at: [start, end]}
run: {steps: 2000}
)", {}, o);
  REQUIRE((*t)->run() == kExitOk);
  auto f = h5::File::open((dir / "results.h5").string(), false);
  auto root = f.root();
  CHECK(root.read_double("observers/liquid/total_volume")[0] == Approx(1e-12).epsilon(1e-14));
  CHECK(root.read_double("observers/liquid/bridge_volume_sum")[0] == 0.0);
  CHECK(root.read_double("observers/liquid/film_volume_sum")[0] == Approx(1e-12).epsilon(1e-14));
  CHECK(root.read_int64("observers/liquid/n_bridges")[0] == 0);
  CHECK(root.read_double("series/liquid_total").back() == Approx(1e-12).epsilon(1e-14));
  CHECK(root.read_double("series/liquid_ruptures").back() == 1);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a bridge that opens past its reach before it ever acted still gives its liquid back", "[laws][liquid]") {
  // Bonded at distribution with gap 0.99 delta_max (delta_max = V^(1/3) = 1e-4 m), the pair opens
  // by 2 um in the first step: the capillary law never holds it, yet the bridge must be reported
  // ruptured and its volume go to the films (split by radii), not vanish with the pair.
  auto t = testing::make_sim(R"(
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005, velocity: [-1, 0, 0], fixed: true}
  - add: {position: [0.001349, 0, 0], radius: 0.00075, velocity: [1, 0, 0], fixed: true}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: capillary/richefeu, kappa: 0.4}
liquid: {type: liquid/homogeneous, bridge_volume: 1.0e-12}
run: {steps: 1}
)");
  auto& sim = **t;
  REQUIRE(liquid_series(sim).at("n_bridges") == 1);
  sim.step();
  CHECK(sim.pairs().active[0] == 0);
  const auto s = liquid_series(sim);
  CHECK(s.at("n_bridges") == 0);
  CHECK(s.at("liquid_ruptures") == 1);
  CHECK(films(sim)[0] == Approx(1e-12 * 0.4).epsilon(1e-14));
  CHECK(films(sim)[1] == Approx(1e-12 * 0.6).epsilon(1e-14));
}

namespace {

// Two touching 1 mm spheres sharing all the water (w = 0.01) in one bridge, written to `dir`.
std::unique_ptr<testing::TestSim> wet_pair(const std::filesystem::path& dir, const std::string& options = "") {
  RunOptions o;
  o.output_dir = dir.string();
  return testing::make_sim(fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
particles:
  - add: {{position: [0, 0, 0], radius: 0.0005}}
  - add: {{position: [0.001, 0, 0], radius: 0.0005}}
integrator: {{type: velocity_verlet, dt: 1.0e-6}}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {{type: capillary/richefeu, kappa: 0.4}}
liquid: {{type: liquid/homogeneous, water_content: 0.01{options}}}
run: {{steps: 20}}
)", fmt::arg("options", options)), {}, o);
}

}  // namespace

TEST_CASE("the conservation check stops a run whose liquid no longer adds up, in every build", "[laws][liquid][guards]") {
  // The violation is injected as a foreign write to the film field (what a plugin writing the
  // shared field, or a mismatched checkpoint, would do); tolerance 1e-10 of the water.
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "granframe_liquid_check";
  std::filesystem::remove_all(dir);
  auto inject = [](Simulation& sim, double fraction) {
    films(sim)[0] += fraction * liquid_series(sim).at("liquid_total");
  };
  SECTION("1e-9 of the water: exit status 3, the diagnosis in /diagnostics") {
    {
      auto t = wet_pair(dir);
      inject(**t, 1e-9);
      CHECK((*t)->run() == kExitUnstable);
    }
    auto f = h5::File::open((dir / "results.h5").string(), false);
    auto root = f.root();
    const std::string reason = root.open_group("diagnostics").attr_string("reason");
    const std::string report = root.open_group("diagnostics").read_string("report");
    INFO(reason);
    CHECK(reason.find("liquid not conserved at step 1") != std::string::npos);
    CHECK(reason.find("relative error 1e-09") != std::string::npos);
    CHECK(report.find("no check passed before") != std::string::npos);
    CHECK(report.find("likely cause: something other than the liquid wrote") != std::string::npos);
  }
  SECTION("1e-12 of the water is round-off: the run ends normally") {
    auto t = wet_pair(dir);
    inject(**t, 1e-12);
    CHECK((*t)->run() == kExitOk);
  }
  SECTION("check_every: 5 finds it at the next multiple of 5 and names the last good check") {
    auto t = wet_pair(dir, ", check_every: 5");
    auto& sim = **t;
    for (int s = 0; s < 7; ++s) REQUIRE_NOTHROW(sim.step());
    inject(sim, 1e-9);
    for (int s = 7; s < 9; ++s) REQUIRE_NOTHROW(sim.step());
    try {
      sim.step();
      FAIL("the check did not fire at step 10");
    } catch (const NumericalError& e) {
      CHECK(std::string(e.what()).find("at step 10") != std::string::npos);
      CHECK(e.diagnosis.find("the last check passed at step 5") != std::string::npos);
    }
  }
  std::filesystem::remove_all(dir);
}
