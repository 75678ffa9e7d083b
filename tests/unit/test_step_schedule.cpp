// What the step's schedule promises a component: the spheres' forces are cleared before
// pre_force, and the contacts' forces are added to what pre_force components put there. (With
// nothing in pre_force the kernel does not clear them: the force assembly sets them.)
#include "harness.hpp"

#include <catch2/catch.hpp>

using namespace granframe;

namespace {
// Pushes sphere 0 along x in pre_force, as an external field or a driven particle would.
class PushFirst final : public Component {
 public:
  static constexpr double kForce = 2e-4;  // N
  static void declare(Declaration& d) { d.summary("test: adds a force to sphere 0 in pre_force"); }
  PhaseMask phases() const override { return phase_bit(Phase::pre_force); }
  void run(Phase, Context& ctx) override { ctx.particles.force[0].x() += kForce; }
};

// Sphere 0 free, spheres 1 and 2 pressed together (an overlap of 1 um).
const char* kScene = R"(
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005}
  - add: {position: [0.01, 0, 0], radius: 0.0005}
  - add: {position: [0.010999, 0, 0], radius: 0.0005}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
run: {steps: 1}
)";

std::unique_ptr<testing::TestSim> make(bool push) {
  auto t = std::make_unique<testing::TestSim>();
  register_builtin_components(t->registry);
  t->registry.add<PushFirst>("test/push_first", Kind::boundary);
  RunOptions options;
  options.progress = false;
  options.write_output = false;
  const std::string yaml = std::string(kScene) + (push ? "boundaries:\n  - {type: test/push_first}\n" : "");
  t->sim = std::make_unique<Simulation>(testing::load_test_scene(*t, yaml), t->registry, options, testing::quiet_logger());
  t->sim->build();
  return t;
}
}  // namespace

TEST_CASE("the spheres' forces are cleared before pre_force and the contacts' forces added to them", "[kernel][schedule]") {
  auto pushed = make(true), free = make(false);
  const double mass = (*pushed)->particles().mass[0];
  constexpr int kSteps = 200;
  for (int s = 0; s < kSteps; ++s) {
    (*pushed)->step();
    (*free)->step();
    // The push, once per step, and no contact's force: the pre_force component's force alone.
    REQUIRE((*pushed)->particles().force[0].x() == PushFirst::kForce);
    REQUIRE((*free)->particles().force[0].x() == 0.0);
    // The pressed pair feels the same contact force in both runs, whichever way the forces were
    // reset (it flies apart within the first steps).
    for (int i : {1, 2}) {
      REQUIRE((*pushed)->particles().force[i] == (*free)->particles().force[i]);
      REQUIRE((*pushed)->particles().velocity[i] == (*free)->particles().velocity[i]);
    }
    if (s == 0) CHECK((*pushed)->particles().force[1].x() < 0.0);  // pushed away from sphere 2
  }
  // Constant force from rest: v = n F dt / m (the half kicks of velocity Verlet add up to it).
  CHECK((*pushed)->particles().velocity[0].x() == Approx(kSteps * PushFirst::kForce * 1e-6 / mass).epsilon(1e-12));
}
