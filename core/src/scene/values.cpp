// Scene values: error collection, parameter values against their declarations, "did you mean",
// and the --set overrides that edit the YAML tree before it is validated.
#include "scene/scene_text.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace granframe {

// ---------------------------------------------------------------------------------------
std::string SceneError::str() const {
  std::string where = file;
  if (line > 0) where += fmt::format(":{}:{}", line, col);
  return where + ": " + (path.empty() ? "" : path + ": ") + message;
}

void SceneErrors::add(const YAML::Mark& m, const std::string& path, const std::string& message) {
  SceneError e{file_, 0, 0, path, message};
  if (m.line >= 0) {
    e.line = m.line + 1;
    e.col = m.column + 1;
  }
  list_.push_back(std::move(e));
}

void SceneErrors::add(const YAML::Node& at, const std::string& path, const std::string& message) {
  add(at.IsDefined() ? at.Mark() : YAML::Mark::null_mark(), path, message);
}

void SceneErrors::add_plain(const std::string& path, const std::string& message) {
  list_.push_back(SceneError{file_, 0, 0, path, message});
}

std::string SceneErrors::report() const {
  std::string s;
  for (auto& e : list_) s += e.str() + "\n";
  s += fmt::format("{} error{} in {}; nothing was run", list_.size(), list_.size() == 1 ? "" : "s", file_);
  return s;
}

// ---------------------------------------------------------------------------------------
namespace {

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1])});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

}  // namespace

namespace scene_text {

std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string s;
  for (std::size_t k = 0; k < v.size(); ++k) s += (k ? sep : "") + v[k];
  return s;
}

std::string node_text(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return fmt::format("a list of {}", n.size());
  return "a map";
}

bool parse_real(const YAML::Node& n, double& v) {
  if (!n.IsScalar()) return false;
  try {
    v = n.as<double>();
  } catch (...) {
    return false;
  }
  return true;
}

}  // namespace scene_text

using scene_text::node_text;
using scene_text::parse_real;

std::string did_you_mean(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = std::max<std::size_t>(2, word.size() / 3) + 1;
  for (auto& c : candidates) {
    std::size_t d = edit_distance(word, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

std::string parse_param_value(const YAML::Node& n, const ParamSpec& spec, ParamValue& out) {
  auto expect = [&](const std::string& what) {
    return fmt::format("expected {}, found {}", what, node_text(n));
  };
  auto check_bounds = [&](double v) -> std::string {
    if (!std::isfinite(v)) return fmt::format("expected a finite number, found {}", node_text(n));
    bool bad = (spec.min && (spec.min_exclusive ? v <= *spec.min : v < *spec.min)) ||
               (spec.max && (spec.max_exclusive ? v >= *spec.max : v > *spec.max));
    if (bad) return fmt::format("value {:g} is out of range {}", v, spec.range_text());
    return "";
  };
  auto vec3_of = [&](const YAML::Node& s, Vec3& x) -> bool {
    if (!s.IsSequence() || s.size() != 3) return false;
    for (int a = 0; a < 3; ++a)
      if (!parse_real(s[a], x[a]) || !std::isfinite(x[a])) return false;
    return true;
  };
  switch (spec.type) {
    case ParamType::real: {
      double v;
      if (!parse_real(n, v)) return expect("a number");
      if (auto e = check_bounds(v); !e.empty()) return e;
      out = v;
      return "";
    }
    case ParamType::integer: {
      std::int64_t v;
      try {
        if (!n.IsScalar()) return expect("a whole number");
        v = n.as<std::int64_t>();
      } catch (...) {
        return expect("a whole number");
      }
      if (auto e = check_bounds(double(v)); !e.empty()) return e;
      out = v;
      return "";
    }
    case ParamType::boolean: {
      try {
        if (!n.IsScalar()) return expect("true or false");
        out = n.as<bool>();
      } catch (...) {
        return expect("true or false");
      }
      return "";
    }
    case ParamType::string:
      if (!n.IsScalar()) return expect("a string");
      out = n.Scalar();
      return "";
    case ParamType::choice: {
      if (!n.IsScalar()) return expect(spec.range_text());
      const std::string v = n.Scalar();
      if (std::find(spec.choices.begin(), spec.choices.end(), v) == spec.choices.end()) {
        auto dm = did_you_mean(v, spec.choices);
        return fmt::format("expected {}, found '{}'{}", spec.range_text(), v,
                           dm.empty() ? "" : "; did you mean '" + dm + "'?");
      }
      out = v;
      return "";
    }
    case ParamType::vec3: {
      Vec3 x;
      if (!vec3_of(n, x)) return expect("a list of 3 numbers [x, y, z]");
      out = x;
      return "";
    }
    case ParamType::real_list: {
      std::vector<double> l;
      if (n.IsScalar()) {
        double v;
        if (!parse_real(n, v)) return expect("a list of numbers");
        l.push_back(v);
      } else if (n.IsSequence()) {
        for (const auto& e : n) {
          double v;
          if (!parse_real(e, v)) return expect("a list of numbers");
          l.push_back(v);
        }
      } else {
        return expect("a list of numbers");
      }
      for (double v : l)
        if (auto e = check_bounds(v); !e.empty()) return e;
      out = l;
      return "";
    }
    case ParamType::string_list: {
      std::vector<std::string> l;
      if (n.IsScalar()) l.push_back(n.Scalar());
      else if (n.IsSequence()) {
        for (const auto& e : n) {
          if (!e.IsScalar()) return expect("a list of strings");
          l.push_back(e.Scalar());
        }
      } else return expect("a list of strings");
      out = l;
      return "";
    }
    case ParamType::box: {
      YAML::Node b = n.IsMap() && n["box"] ? n["box"] : n;
      BoxValue v;
      if (!b.IsSequence() || b.size() != 2 || !vec3_of(b[0], v[0]) || !vec3_of(b[1], v[1]))
        return expect("a box [[xlo, ylo, zlo], [xhi, yhi, zhi]] (or {box: ...})");
      for (int a = 0; a < 3; ++a)
        if (!(v[1][a] > v[0][a]))
          return fmt::format("box upper corner must exceed the lower one on every axis (axis {})", "xyz"[a]);
      out = v;
      return "";
    }
  }
  return "unsupported parameter type";
}

namespace scene_text {

void apply_override(YAML::Node& root, const std::string& o, SceneErrors& errors) {
  const auto eq = o.find('=');
  if (eq == std::string::npos || eq == 0) {
    errors.add_plain("--set " + o, "expected KEY.PATH=VALUE, e.g. integrator.dt=5e-7");
    return;
  }
  const std::string key = o.substr(0, eq), value_text = o.substr(eq + 1);
  std::vector<std::string> parts;
  std::stringstream ss(key);
  for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
  YAML::Node value;
  try {
    value = YAML::Load(value_text);
  } catch (const YAML::Exception& e) {
    errors.add_plain("--set " + key, "value '" + value_text + "' is not valid YAML: " + e.msg);
    return;
  }
  YAML::Node cur;
  cur.reset(root);
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const std::string& part = parts[k];
    const bool last = k + 1 == parts.size();
    if (cur.IsSequence()) {
      int index = -1;
      try {
        std::size_t used = 0;
        index = std::stoi(part, &used);
        if (used != part.size()) index = -1;
      } catch (...) {
      }
      if (index < 0) {  // match an item by name, then by type
        for (std::size_t q = 0; q < cur.size() && index < 0; ++q)
          if (cur[q].IsMap() && ((cur[q]["name"] && cur[q]["name"].Scalar() == part) ||
                                 (cur[q]["type"] && cur[q]["type"].Scalar() == part)))
            index = static_cast<int>(q);
      }
      if (index < 0 || index >= static_cast<int>(cur.size())) {
        errors.add_plain("--set " + key, fmt::format("no item '{}' in a list of {}", part, cur.size()));
        return;
      }
      if (last) {
        cur[index] = value;
        return;
      }
      YAML::Node next = cur[index];
      cur.reset(next);
    } else if (cur.IsMap() || cur.IsNull()) {
      if (last) {
        cur[part] = value;
        return;
      }
      if (!cur[part]) cur[part] = YAML::Node(YAML::NodeType::Map);
      YAML::Node next = cur[part];
      cur.reset(next);
    } else {
      errors.add_plain("--set " + key, "'" + part + "' is below a scalar value");
      return;
    }
  }
}

}  // namespace scene_text
}  // namespace granframe
