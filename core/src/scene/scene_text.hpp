// The scene loader's text helpers and --set overrides, shared by its two files.
#pragma once
#include "scene/scene.hpp"

#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

namespace granframe::scene_text {

std::string join(const std::vector<std::string>& v, const std::string& sep = ", ");
// What a node holds, for messages: "'abc'", "a list of 3", "a map", "nothing".
std::string node_text(const YAML::Node& n);
// A scalar read as a number; false if it is not one.
bool parse_real(const YAML::Node& n, double& v);
// --set KEY.PATH=VALUE: edits the YAML tree before validation, so the stored scene text is the
// one that ran and every check applies to overridden values too. Errors go to `errors`.
void apply_override(YAML::Node& root, const std::string& o, SceneErrors& errors);

}  // namespace granframe::scene_text
