// Registry, parameter declarations and validation, plugin loading and refusal.
#include "harness.hpp"

#include <granframe/version.hpp>

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>

using namespace granframe;

TEST_CASE("parameter values are validated against type and range", "[params]") {
  ParamSpec s;
  s.name = "kn";
  s.type = ParamType::real;
  s.min = 0;
  s.min_exclusive = true;
  ParamValue v;
  CHECK(parse_param_value(YAML::Load("1000"), s, v).empty());
  CHECK(std::get<double>(v) == 1000.0);
  CHECK(parse_param_value(YAML::Load("0"), s, v).find("out of range (0, inf)") != std::string::npos);
  CHECK(parse_param_value(YAML::Load("abc"), s, v).find("expected a number") != std::string::npos);
  CHECK(parse_param_value(YAML::Load(".nan"), s, v).find("finite") != std::string::npos);
  CHECK(parse_param_value(YAML::Load("[1, 2]"), s, v).find("expected a number") != std::string::npos);
  s.type = ParamType::integer;
  s.min = 1;
  s.min_exclusive = false;
  CHECK(parse_param_value(YAML::Load("2.5"), s, v).find("whole number") != std::string::npos);
  CHECK(parse_param_value(YAML::Load("3"), s, v).empty());
  s.type = ParamType::choice;
  s.choices = {"half_step", "predicted"};
  CHECK(parse_param_value(YAML::Load("predicted"), s, v).empty());
  CHECK(parse_param_value(YAML::Load("predictd"), s, v).find("did you mean 'predicted'") != std::string::npos);
  s.type = ParamType::vec3;
  CHECK(parse_param_value(YAML::Load("[1, 2, 3]"), s, v).empty());
  CHECK(std::get<Vec3>(v) == Vec3(1, 2, 3));
  s.type = ParamType::box;
  CHECK(parse_param_value(YAML::Load("{box: [[0,0,0],[1,1,1]]}"), s, v).empty());
  CHECK(parse_param_value(YAML::Load("[[0,0,0],[1,1,1]]"), s, v).empty());
}

// The texts that `granframe describe`, the stage log and the range errors print.
TEST_CASE("parameter values and ranges print as a scene would write them", "[params]") {
  ParamSpec s;
  CHECK(s.value_text(ParamValue{2.5}) == "2.5");
  CHECK(s.value_text(ParamValue{std::int64_t{7}}) == "7");
  CHECK(s.value_text(ParamValue{true}) == "true");
  CHECK(s.value_text(ParamValue{Vec3(1, 0, -2)}) == "[1, 0, -2]");
  CHECK(s.value_text(ParamValue{std::vector<double>{}}) == "[]");
  CHECK(s.value_text(ParamValue{std::vector<double>{0.5, 3}}) == "[0.5, 3]");
  CHECK(s.value_text(ParamValue{std::vector<std::string>{"a", "bc"}}) == "[a, bc]");
  CHECK(s.value_text(ParamValue{BoxValue{Vec3(0, 0, 0), Vec3(1, 2, 3)}}) == "[[0, 0, 0], [1, 2, 3]]");
  s.min = 0;
  s.max = 1;
  s.max_exclusive = true;
  CHECK(s.range_text() == "[0, 1)");
  s.type = ParamType::choice;
  s.choices = {"half_step", "predicted"};
  CHECK(s.range_text() == "one of half_step|predicted");
}

TEST_CASE("did you mean proposes close names only", "[params]") {
  CHECK(did_you_mean("alpha_nn", {"alpha_n", "clip"}) == "alpha_n");
  CHECK(did_you_mean("zzzzzz", {"alpha_n", "clip"}).empty());
}

TEST_CASE("the loader reads manifests and loads only the libraries a scene names", "[plugins]") {
  testing::TestSim t;
  register_builtin_components(t.registry);
  REQUIRE(t.loader.provider("elastic/linear"));
  CHECK(t.loader.provider("elastic/linear")->name == "contact");
  Scene s = testing::load_test_scene(t, R"(
granframe: 1
materials: {glass: {density: 2700}}
particles: [{add: {position: [0, 0, 0], radius: 0.001}}]
integrator: {type: velocity_verlet, dt: 1.0e-6}
run: {steps: 1}
)");
  CHECK(s.libraries_loaded == std::vector<std::string>{"integrators"});
  for (auto& lib : t.loader.libraries()) CHECK(lib.loaded == (lib.name == "integrators"));
  CHECK(t.registry.find("elastic/linear") == nullptr);  // not loaded, so not registered
}

TEST_CASE("a plugin built for another ABI is refused with a rebuild message", "[plugins]") {
  testing::TestSim t;
  const std::string dir = std::string(GRANFRAME_BINARY_DIR) + "/test_plugins/";
  try {
    t.loader.load_file(dir + "libtest_plugin_bad_abi.so", t.registry);
    FAIL("the bad-ABI plugin was loaded");
  } catch (const UsageError& e) {
    const std::string m = e.what();
    CHECK(m.find("built for granframe plugin ABI " + std::to_string(GRANFRAME_ABI_VERSION + 998)) != std::string::npos);
    CHECK(m.find("rebuild the plugin") != std::string::npos);
  }
  try {
    t.loader.load_file(dir + "libtest_plugin_not_a_plugin.so", t.registry);
    FAIL("a library without entry point was loaded");
  } catch (const UsageError& e) {
    CHECK(std::string(e.what()).find("is not a granframe plugin") != std::string::npos);
  }
  try {
    t.loader.load_file(dir + "does_not_exist.so", t.registry);
    FAIL("a missing file was loaded");
  } catch (const UsageError& e) {
    CHECK(std::string(e.what()).find("cannot load plugin") != std::string::npos);
  }
}

TEST_CASE("every installed component declares documented parameters", "[plugins]") {
  testing::TestSim t;
  register_builtin_components(t.registry);
  t.loader.load_all(t.registry);
  auto all = t.registry.all();
  std::set<std::string> registered;
  for (auto* c : all) registered.insert(c->type);
  // Every type a built plugin's manifest lists is registered, and nothing else is: a plugin
  // whose library failed to load, or a type registered under another name, shows here.
  std::set<std::string> listed;
  for (const auto& entry : std::filesystem::directory_iterator(std::string(GRANFRAME_BINARY_DIR) + "/plugins")) {
    if (entry.path().extension() != ".types") continue;
    std::ifstream in(entry.path());
    for (std::string line; std::getline(in, line);)
      if (!line.empty()) listed.insert(line);
  }
  CHECK(registered == listed);
  // The types docs/interface.md fixes: a plugin folder dropped from the build takes its manifest
  // with it, so these are named here.
  for (const char* type : {"velocity_verlet", "elastic/linear", "damping/normal_viscous", "capillary/richefeu",
                           "friction/viscous_coulomb", "liquid/homogeneous",
                           "boundary/wall_box", "boundary/plane", "body/gravity", "equilibrium", "snapshot",
                           "particle_stress", "bonds", "force_pdf", "connectivity", "partial_pressure", "liquid"}) {
    INFO(type);
    CHECK(registered.count(type) == 1);
  }
  for (auto* c : all) {
    INFO(c->type);
    CHECK_FALSE(c->declaration.summary_text().empty());
    for (auto& p : c->declaration.params()) {
      INFO(p.name);
      CHECK_FALSE(p.doc.empty());
    }
  }
}

TEST_CASE("command-line overrides (--set) reach any scene key by path, list items by index or type", "[scene]") {
  testing::TestSim t;
  register_builtin_components(t.registry);
  const std::string yaml = R"(
granframe: 1
materials: {glass: {density: 2700}}
particles: [{add: {position: [0, 0, 0], radius: 0.001}}]
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: damping/normal_viscous, alpha_n: 0.8}
run: {steps: 1}
)";
  Scene s = testing::load_test_scene(t, yaml, {"integrator.dt=5e-7", "interactions.1.clip=true", "interactions.elastic/linear.kn=2000"});
  CHECK(s.integrator.params.real("dt") == 5e-7);
  CHECK(s.interactions[1].params.boolean("clip"));
  CHECK(s.interactions[0].params.real("kn") == 2000);
  CHECK(s.text_as_run.find("5e-7") != std::string::npos);  // the stored scene is the one that ran
  CHECK_THROWS_WITH(testing::load_test_scene(t, yaml, {"interactions.5.kn=1"}), Catch::Contains("no item '5' in a list of 2"));
  CHECK_THROWS_WITH(testing::load_test_scene(t, yaml, {"integrator.dt=-1"}), Catch::Contains("out of range"));
  CHECK_THROWS_WITH(testing::load_test_scene(t, yaml, {"integrator.dt"}), Catch::Contains("expected KEY.PATH=VALUE"));
}
