// Typed, documented parameters: a component declares each once (type, unit, default, range,
// doc); that one declaration drives scene validation, `granframe plugins` and the docs.
#pragma once
#include <granframe/types.hpp>

#include <array>
#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace granframe {

enum class ParamType { real, integer, boolean, string, choice, vec3, real_list, string_list, box };
const char* to_string(ParamType t);

using BoxValue = std::array<Vec3, 2>;
using ParamValue = std::variant<double, std::int64_t, bool, std::string, Vec3,
                                std::vector<double>, std::vector<std::string>, BoxValue>;

struct ParamSpec {
  std::string name;
  ParamType type = ParamType::real;
  std::string unit;  // SI unit, "-" when dimensionless, empty for non-physical values
  std::string doc;
  std::optional<ParamValue> default_value;
  bool required = false;  // no default and must be given
  std::optional<double> min, max;  // numeric bounds (on every element of a list)
  bool min_exclusive = false, max_exclusive = false;
  std::vector<std::string> choices;  // for ParamType::choice

  std::string range_text() const;  // e.g. "(0, inf)", "[0, 1]", "one of a|b"
  std::string value_text(const ParamValue& v) const;
};

// Fluent builder for one parameter inside declare(). Example:
//   d.real("kn").unit("N/m").positive().doc("normal stiffness").def(1000.0);
class ParamBuilder {
 public:
  explicit ParamBuilder(ParamSpec& s) : s_(s) {}
  ParamBuilder& unit(std::string u) { s_.unit = std::move(u); return *this; }
  ParamBuilder& doc(std::string d) { s_.doc = std::move(d); return *this; }
  // By reference and copied: GCC 12 warned (-Wmaybe-uninitialized, wrongly) of the variant's move
  // in the sanitizer build.
  ParamBuilder& def(const ParamValue& v) { s_.default_value.emplace(v); s_.required = false; return *this; }
  ParamBuilder& required() { s_.required = true; s_.default_value.reset(); return *this; }
  ParamBuilder& optional() { s_.required = false; s_.default_value.reset(); return *this; }
  ParamBuilder& min(double v, bool exclusive = false) { s_.min = v; s_.min_exclusive = exclusive; return *this; }
  ParamBuilder& max(double v, bool exclusive = false) { s_.max = v; s_.max_exclusive = exclusive; return *this; }
  ParamBuilder& positive() { return min(0.0, true); }
  ParamBuilder& non_negative() { return min(0.0, false); }
  ParamBuilder& choices(std::vector<std::string> c) { s_.choices = std::move(c); return *this; }

 private:
  ParamSpec& s_;
};

// Validated values for one component instance. Every declared parameter with a default is
// present; an `optional()` parameter is present only if the scene gave it.
class Params {
 public:
  bool has(const std::string& name) const { return values_.count(name) != 0; }
  void set(const std::string& name, ParamValue v) { values_[name] = std::move(v); }
  const ParamValue& value(const std::string& name) const;

  double real(const std::string& name) const { return get<double>(name); }
  std::int64_t integer(const std::string& name) const { return get<std::int64_t>(name); }
  bool boolean(const std::string& name) const { return get<bool>(name); }
  const std::string& string(const std::string& name) const { return get<std::string>(name); }
  const Vec3& vec3(const std::string& name) const { return get<Vec3>(name); }
  const std::vector<double>& reals(const std::string& name) const { return get<std::vector<double>>(name); }
  const std::vector<std::string>& strings(const std::string& name) const { return get<std::vector<std::string>>(name); }
  const BoxValue& box(const std::string& name) const { return get<BoxValue>(name); }

  template <class T>
  const T& get(const std::string& name) const {
    const ParamValue& v = value(name);
    if (auto* p = std::get_if<T>(&v)) return *p;
    throw std::logic_error("parameter '" + name + "' read with the wrong type");
  }
  const std::map<std::string, ParamValue>& all() const { return values_; }

 private:
  std::map<std::string, ParamValue> values_;
};

}  // namespace granframe
