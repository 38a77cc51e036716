#pragma once
/// @file
/// Component parameters: each component declares its options struct once (name, member, unit,
/// doc, choices); the same declaration parses YAML (rejecting unknown keys and wrong types with
/// file:line) and documents the component (`encircle components`). Ranges are not declared here:
/// they belong to the options struct's validate() (encircle/core/check.hpp), whose OptionError
/// names each broken option; the registry reports it at that manifest key's file:line and
/// derives the documented rule from the same validate(). No YAML types appear here: the
/// manifest loader hands over ParamNode.
#include <cmath>
#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "encircle/runtime/diagnostic.hpp"

namespace encircle::runtime {

/// A YAML value with its location, independent of the YAML library.
struct ParamNode {
  enum class Kind { kNull, kScalar, kSequence, kMap };
  Kind kind = Kind::kNull;
  std::string scalar;
  std::vector<ParamNode> items;                            ///< kSequence
  std::vector<std::pair<std::string, ParamNode>> entries;  ///< kMap, in file order
  std::vector<int> key_lines;                              ///< kMap: line of each key
  std::string file;
  int line = 0;

  // Out of line (params.cpp): ParamNode holds pairs of itself, and an inline implicit destructor
  // would instantiate std::pair<std::string, ParamNode> while ParamNode is still incomplete —
  // GCC accepts that, clang with libstdc++ refuses it (the `fuzz` preset builds with clang).
  ParamNode();
  ~ParamNode();
  ParamNode(const ParamNode&);
  ParamNode(ParamNode&&) noexcept;
  ParamNode& operator=(const ParamNode&);
  ParamNode& operator=(ParamNode&&) noexcept;

  const ParamNode* find(const std::string& key) const {
    for (const auto& [k, v] : entries) {
      if (k == key) return &v;
    }
    return nullptr;
  }
  Diagnostic error(const std::string& msg) const { return {file, line, msg}; }
};

/// How one parameter is documented.
struct ParamSpec {
  std::string name;
  std::string type;  ///< "double", "int", "bool", "string", "list<double>", "list<string>", ...
  std::string unit;  ///< "m", "s", "rad", "1" (dimensionless), "" (n/a)
  std::string doc;
  std::string default_text;
  std::string rule;  ///< "in (0, 1]", ">= 0", "one of a, b", "" when any value is fine
  bool required = false;
};

namespace detail {

// Scalar conversions with exact error messages.
bool parse_scalar(const std::string& s, double& out);
bool parse_scalar(const std::string& s, std::int64_t& out);
bool parse_scalar(const std::string& s, bool& out);

template <class T>
std::string type_name() {
  if constexpr (std::is_same_v<T, bool>) return "bool";
  else if constexpr (std::is_integral_v<T>) return "int";
  else if constexpr (std::is_floating_point_v<T>) return "double";
  else if constexpr (std::is_same_v<T, std::string>) return "string";
  else if constexpr (std::is_same_v<T, std::vector<double>>) return "list<double>";
  else if constexpr (std::is_same_v<T, std::vector<std::string>>) return "list<string>";
  else if constexpr (std::is_same_v<T, std::vector<std::vector<double>>>) return "list<list<double>>";
  else return "custom";
}

template <class T>
std::string to_text(const T& v) {
  std::ostringstream os;
  if constexpr (std::is_same_v<T, bool>) {
    os << (v ? "true" : "false");
  } else if constexpr (std::is_same_v<T, std::string>) {
    os << '"' << v << '"';
  } else if constexpr (std::is_arithmetic_v<T>) {
    os << v;
  } else if constexpr (std::is_same_v<T, std::vector<double>> || std::is_same_v<T, std::vector<std::string>> ||
                       std::is_same_v<T, std::vector<std::vector<double>>>) {
    os << '[';
    for (std::size_t i = 0; i < v.size(); ++i) os << (i ? ", " : "") << to_text(v[i]);
    os << ']';
  }
  return os.str();
}

// Parses a node into T; returns a message on failure.
template <class T>
std::optional<std::string> parse_value(const ParamNode& n, T& out) {
  if constexpr (std::is_same_v<T, std::string>) {
    if (n.kind != ParamNode::Kind::kScalar) return "expected a string";
    out = n.scalar;
    return std::nullopt;
  } else if constexpr (std::is_same_v<T, bool>) {
    if (n.kind != ParamNode::Kind::kScalar || !parse_scalar(n.scalar, out)) return "expected true or false";
    return std::nullopt;
  } else if constexpr (std::is_integral_v<T>) {
    std::int64_t v = 0;
    if (n.kind != ParamNode::Kind::kScalar || !parse_scalar(n.scalar, v)) return "expected an integer";
    if constexpr (std::is_unsigned_v<T>) {
      if (v < 0 || static_cast<std::uint64_t>(v) > static_cast<std::uint64_t>(std::numeric_limits<T>::max())) {
        return "must be a non-negative integer in range";
      }
    } else {
      if (v < static_cast<std::int64_t>(std::numeric_limits<T>::min()) ||
          v > static_cast<std::int64_t>(std::numeric_limits<T>::max())) {
        return "integer out of range for this parameter";
      }
    }
    out = static_cast<T>(v);
    return std::nullopt;
  } else if constexpr (std::is_floating_point_v<T>) {
    double v = 0;
    if (n.kind != ParamNode::Kind::kScalar || !parse_scalar(n.scalar, v)) return "expected a number";
    if (!std::isfinite(v)) return "must be finite";
    out = static_cast<T>(v);
    return std::nullopt;
  } else if constexpr (std::is_same_v<T, std::vector<double>> || std::is_same_v<T, std::vector<std::string>> ||
                       std::is_same_v<T, std::vector<std::vector<double>>>) {
    if (n.kind != ParamNode::Kind::kSequence) return "expected a list";
    T v;
    for (std::size_t i = 0; i < n.items.size(); ++i) {
      typename T::value_type e{};
      if (auto err = parse_value(n.items[i], e)) return "element " + std::to_string(i) + ": " + *err;
      v.push_back(std::move(e));
    }
    out = std::move(v);
    return std::nullopt;
  } else {
    static_assert(sizeof(T) == 0, "unsupported parameter type: use custom()");
  }
}

}  // namespace detail

/// Type-erased parameter field: parse into / format from an options object.
struct FieldInfo {
  ParamSpec spec;
  /// Further names validate() knows this option by (scope.field, e.g. "geometric_median.tolerance");
  /// the parameter's own name always matches "<any scope>.<name>".
  std::vector<std::string> validated_as;
  std::function<void(void* options, const ParamNode& value, std::vector<Diagnostic>& errors)> parse;
  std::function<std::string(const void* options)> format;
};

/// Fluent declaration of one field: choices, required, the name validate() uses. Ranges are not
/// declared here: the options struct's validate() owns them (one owner per rule).
template <class O, class T>
class FieldDecl {
 public:
  using Access = std::function<T&(O&)>;
  FieldDecl(FieldInfo& info, Access access) : info_(&info), access_(std::move(access)) { rebuild(); }

  FieldDecl& choices(std::vector<std::string> c) {
    choices_ = std::move(c);
    std::string r = "one of ";
    for (std::size_t i = 0; i < choices_.size(); ++i) r += (i ? ", " : "") + choices_[i];
    info_->spec.rule = r;
    rebuild();
    return *this;
  }
  /// validate() names this option differently ("scope.field" or "field"): an OptionIssue with
  /// that name is reported at this parameter's manifest line, and its rule documents it.
  FieldDecl& validated_as(std::string option) {
    info_->validated_as.push_back(std::move(option));
    return *this;
  }
  /// The manifest must give this parameter (no usable default).
  FieldDecl& required() {
    info_->spec.required = true;
    return *this;
  }

 private:
  void rebuild() {
    auto access = access_;
    auto self = *this;  // captured copy of the rules
    info_->parse = [access, self](void* o, const ParamNode& n, std::vector<Diagnostic>& errors) {
      T v{};
      const std::string& name = self.info_->spec.name;
      if (auto err = detail::parse_value(n, v)) {
        errors.push_back(n.error("parameter '" + name + "': " + *err));
        return;
      }
      if constexpr (std::is_same_v<T, std::string>) {
        if (!self.choices_.empty()) {
          bool ok = false;
          for (const auto& c : self.choices_) ok = ok || c == v;
          if (!ok) {
            errors.push_back(n.error("parameter '" + name + "' = '" + v + "': must be " + self.info_->spec.rule));
            return;
          }
        }
      }
      access(*static_cast<O*>(o)) = std::move(v);
    };
    info_->format = [access](const void* o) {
      return detail::to_text(access(*const_cast<O*>(static_cast<const O*>(o))));
    };
  }

  FieldInfo* info_;
  Access access_;
  std::vector<std::string> choices_;
};

/// The parameter declarations of one options struct.
template <class O>
class ParamDecl {
 public:
  template <class T>
  FieldDecl<O, T> param(std::string name, T O::*member, std::string unit, std::string doc) {
    return add<T>(std::move(name), std::move(unit), std::move(doc), [member](O& o) -> T& { return o.*member; });
  }
  /// A parameter stored in a nested options struct (e.g. the core's options inside the
  /// component's): param("gain", &Params::core, &CoreOptions::gain, ...).
  template <class S, class T>
  FieldDecl<O, T> param(std::string name, S O::*outer, T S::*inner, std::string unit, std::string doc) {
    return add<T>(std::move(name), std::move(unit), std::move(doc),
                  [outer, inner](O& o) -> T& { return (o.*outer).*inner; });
  }
  /// Two levels down: param("fps", &Params::camera, &CameraOptions::source, &SourceOptions::fps, ...).
  template <class S1, class S2, class T>
  FieldDecl<O, T> param(std::string name, S1 O::*outer, S2 S1::*middle, T S2::*inner, std::string unit,
                        std::string doc) {
    return add<T>(std::move(name), std::move(unit), std::move(doc),
                  [outer, middle, inner](O& o) -> T& { return ((o.*outer).*middle).*inner; });
  }
  /// A parameter reached through any accessor (deeper nesting).
  template <class T>
  FieldDecl<O, T> param_at(std::string name, std::function<T&(O&)> access, std::string unit, std::string doc) {
    return add<T>(std::move(name), std::move(unit), std::move(doc), std::move(access));
  }
  /// A parameter whose manifest value is one of a few names, stored as the core's enum:
  /// choice("law", [](P& p) -> Law& { return p.core.law; }, doc, {{"pid", Law::kPid}, ...}).
  template <class E>
  void choice(std::string name, std::function<E&(O&)> access, std::string doc,
              std::vector<std::pair<std::string, E>> names) {
    FieldInfo f;
    f.spec.name = name;
    f.spec.type = "string";
    f.spec.doc = std::move(doc);
    std::string rule = "one of ";
    for (std::size_t i = 0; i < names.size(); ++i) rule += (i ? ", " : "") + names[i].first;
    f.spec.rule = rule;
    f.parse = [access, names, name, rule](void* o, const ParamNode& n, std::vector<Diagnostic>& errors) {
      if (n.kind != ParamNode::Kind::kScalar) {
        errors.push_back(n.error("parameter '" + name + "': expected a string"));
        return;
      }
      for (const auto& [text, value] : names) {
        if (text == n.scalar) {
          access(*static_cast<O*>(o)) = value;
          return;
        }
      }
      errors.push_back(n.error("parameter '" + name + "' = '" + n.scalar + "': must be " + rule));
    };
    f.format = [access, names](const void* o) -> std::string {
      const E& v = access(*const_cast<O*>(static_cast<const O*>(o)));
      for (const auto& [text, value] : names) {
        if (value == v) return '"' + text + '"';
      }
      return "?";
    };
    fields_.push_back(std::move(f));
  }
  /// A parameter with its own parser (lists of maps and other structures).
  void custom(std::string name, std::string type, std::string doc,
              std::function<void(O&, const ParamNode&, std::vector<Diagnostic>&)> parse,
              std::function<std::string(const O&)> format) {
    FieldInfo f;
    f.spec.name = std::move(name);
    f.spec.type = std::move(type);
    f.spec.doc = std::move(doc);
    f.parse = [parse](void* o, const ParamNode& n, std::vector<Diagnostic>& e) { parse(*static_cast<O*>(o), n, e); };
    f.format = [format](const void* o) { return format(*static_cast<const O*>(o)); };
    fields_.push_back(std::move(f));
  }
  std::deque<FieldInfo>& fields() { return fields_; }

 private:
  template <class T>
  FieldDecl<O, T> add(std::string name, std::string unit, std::string doc, std::function<T&(O&)> access) {
    fields_.push_back(FieldInfo{});
    FieldInfo& f = fields_.back();
    f.spec.name = std::move(name);
    f.spec.type = detail::type_name<T>();
    f.spec.unit = std::move(unit);
    f.spec.doc = std::move(doc);
    return FieldDecl<O, T>(f, std::move(access));
  }

  std::deque<FieldInfo> fields_;  // deque: FieldDecl keeps a pointer to its FieldInfo
};

}  // namespace encircle::runtime
