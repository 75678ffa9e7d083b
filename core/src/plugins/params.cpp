// Parameter metadata formatting and lookup.
#include <granframe/component.hpp>
#include <granframe/params.hpp>

#include <fmt/format.h>

#include <limits>

namespace granframe {

const char* to_string(ParamType t) {
  switch (t) {
    case ParamType::real: return "real";
    case ParamType::integer: return "integer";
    case ParamType::boolean: return "boolean";
    case ParamType::string: return "string";
    case ParamType::choice: return "choice";
    case ParamType::vec3: return "vector3";
    case ParamType::real_list: return "list of reals";
    case ParamType::string_list: return "list of strings";
    case ParamType::box: return "box";
  }
  return "?";
}

const char* to_string(Kind k) {
  switch (k) {
    case Kind::integrator: return "integrator";
    case Kind::interaction: return "interaction";
    case Kind::boundary: return "boundary";
    case Kind::liquid: return "liquid";
    case Kind::observer: return "observer";
    case Kind::generator: return "generator";
    case Kind::condition: return "condition";
  }
  return "?";
}

const char* to_string(Phase p) {
  switch (p) {
    case Phase::pre_step: return "pre_step";
    case Phase::integrate_first: return "integrate_first";
    case Phase::neighbour: return "neighbour";
    case Phase::pre_force: return "pre_force";
    case Phase::interaction: return "interaction";
    case Phase::post_force: return "post_force";
    case Phase::integrate_second: return "integrate_second";
    case Phase::contact_events: return "contact_events";
    case Phase::post_step: return "post_step";
    case Phase::count: break;
  }
  return "?";
}

namespace {
std::string num(double v) {
  if (v == std::numeric_limits<double>::infinity()) return "inf";
  if (v == -std::numeric_limits<double>::infinity()) return "-inf";
  return fmt::format("{:g}", v);
}
}  // namespace

std::string ParamSpec::range_text() const {
  if (type == ParamType::choice) {
    std::string s = "one of ";
    for (std::size_t k = 0; k < choices.size(); ++k) s.append(k ? "|" : "").append(choices[k]);
    return s;
  }
  if (!min && !max) return "";
  return fmt::format("{}{}, {}{}", min && !min_exclusive ? "[" : "(", min ? num(*min) : "-inf",
                     max ? num(*max) : "inf", max && !max_exclusive ? "]" : ")");
}

std::string ParamSpec::value_text(const ParamValue& v) const {
  struct V {
    std::string operator()(double d) const { return num(d); }
    std::string operator()(std::int64_t i) const { return std::to_string(i); }
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(const std::string& s) const { return s; }
    std::string operator()(const Vec3& x) const { return fmt::format("[{}, {}, {}]", num(x[0]), num(x[1]), num(x[2])); }
    std::string operator()(const std::vector<double>& l) const {
      std::string s = "[";
      for (std::size_t k = 0; k < l.size(); ++k) s.append(k ? ", " : "").append(num(l[k]));
      return s.append("]");
    }
    std::string operator()(const std::vector<std::string>& l) const {
      std::string s = "[";
      for (std::size_t k = 0; k < l.size(); ++k) s.append(k ? ", " : "").append(l[k]);
      return s.append("]");
    }
    // fmt rather than "[" + string: GCC 12 warns of an overlap (-Wrestrict) in the inlined insert, wrongly.
    std::string operator()(const BoxValue& b) const { return fmt::format("[{}, {}]", (*this)(b[0]), (*this)(b[1])); }
  };
  return std::visit(V{}, v);
}

const ParamValue& Params::value(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) throw std::logic_error("parameter '" + name + "' is not set (declare a default or check has())");
  return it->second;
}

}  // namespace granframe
