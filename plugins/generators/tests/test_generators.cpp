// Particle sources: reading back a results snapshot, text files with bad lines, random
// placement without overlap and with exact class counts.
#include "harness.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <filesystem>
#include <fstream>

using namespace granframe;
namespace fs = std::filesystem;

TEST_CASE("a snapshot of a results file is a particle source", "[generators]") {
  const fs::path dir = fs::temp_directory_path() / "granframe_gen_h5";
  fs::remove_all(dir);
  RunOptions o;
  o.output_dir = dir.string();
  auto first = testing::make_sim(R"(
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - {generate: lattice, diameter: 0.001, material: glass, random_velocity: 0.01, region: {box: [[0, 0, 0], [0.004, 0.004, 0.004]]}}
integrator: {type: velocity_verlet, dt: 1.0e-6}
observers: [{type: snapshot, at: end}]
run: {steps: 50}
)", {}, o);
  REQUIRE((*first)->run() == kExitOk);
  const auto& p1 = (*first)->particles();
  auto second = testing::make_sim(fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
particles:
  - {{file: {}, material: glass, keep_velocity: true}}
integrator: {{type: velocity_verlet, dt: 1.0e-6}}
run: {{steps: 1}}
)", (dir / "results.h5").string()));
  const auto& p2 = (*second)->particles();
  REQUIRE(p2.size() == p1.size());
  for (std::size_t i = 0; i < p1.size(); ++i) {
    CHECK(p2.position[i] == p1.position[p1.local(static_cast<GlobalId>(i))]);
    CHECK(p2.velocity[i] == p1.velocity[p1.local(static_cast<GlobalId>(i))]);
  }
  fs::remove_all(dir);
}

TEST_CASE("a particle file with a bad line is refused naming file and line", "[generators]") {
  const fs::path f = fs::temp_directory_path() / "granframe_bad_particles.txt";
  {
    std::ofstream out(f);
    out << "# x y z r\n0 0 0 0.001\n0.003 0 0 abc\n";
  }
  const std::string yaml = fmt::format(R"(
granframe: 1
materials: {{glass: {{density: 2700}}}}
particles: [{{file: {}, material: glass}}]
integrator: {{type: velocity_verlet, dt: 1.0e-6}}
run: {{steps: 1}}
)", f.string());
  CHECK_THROWS_WITH(testing::make_sim(yaml), Catch::Contains(f.string() + ":3: expected four numbers"));
  fs::remove(f);
}

TEST_CASE("random placement: exact class counts and no overlap", "[generators]") {
  auto t = testing::make_sim(R"(
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - {generate: random, count: 2000, diameters: [0.001, 0.0015, 0.002], material: glass,
     region: {box: [[0, 0, 0], [0.03, 0.03, 0.03]]}}
integrator: {type: velocity_verlet, dt: 1.0e-6}
run: {steps: 1}
)");
  const auto& p = (*t)->particles();
  REQUIRE(p.size() == 2000);
  int n[3] = {0, 0, 0};
  for (double r : p.radius) n[r < 0.0006 ? 0 : r < 0.0009 ? 1 : 2]++;
  CHECK(n[0] == 667);  // 2000 in thirds: 667, 667, 666
  CHECK(n[1] == 667);
  CHECK(n[2] == 666);
  std::size_t overlaps = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j)
      if ((p.position[i] - p.position[j]).norm() < p.radius[i] + p.radius[j]) ++overlaps;
  CHECK(overlaps == 0);
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      CHECK(p.position[i][a] - p.radius[i] >= 0.0);
      CHECK(p.position[i][a] + p.radius[i] <= 0.03);
    }
}
