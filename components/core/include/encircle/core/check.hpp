#pragma once
/// @file
/// Option validation in the style of ceres' OPTION_GE: one function per options struct collects
/// every broken rule, each naming the field ("orbit_controller.desired_ratio = 1.4: must be in
/// (0, 1]"). Libraries never exit(); they return or throw these messages.
///
/// Each option rule has one owner: the options struct's validate(), written with an
/// OptionChecker. It throws OptionError, which carries every broken rule with the option's name,
/// so a caller that knows where an option came from (the component registry knows each manifest
/// key's file:line) can point at it. The same validate() documents its rules: run under a
/// RuleRecording, the checker records each rule ("> 0", "in [1, 100]") instead of failing, and
/// `encircle components` prints what was recorded — a range is written once, in validate().
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace encircle {

/// Thrown when options or inputs break a documented rule; what() names the field and the rule.
class InvalidArgument : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

namespace detail {
inline std::string option_name(const std::string& scope, const std::string& field) {
  std::string f;
  int depth = 0;
  for (char ch : field) {
    if (ch == '[')
      ++depth;
    else if (ch == ']')
      --depth;
    else if (depth == 0)
      f += ch;
  }
  return scope.empty() ? f : scope + "." + f;
}
}  // namespace detail

/// One broken rule: where (scope "camera.source", field "fps" or "k[0]") and the full message
/// ("camera.source.fps = 0: must be > 0").
struct OptionIssue {
  std::string scope;
  std::string field;
  std::string message;
  /// scope.field without element indices ("k[0]" -> "sim_camera.renderer.camera.k",
  /// "balls[2].hsv" -> "stereo_target.balls.hsv").
  std::string option() const { return detail::option_name(scope, field); }
};

/// The options broke one or more rules; issues() names each option. what() lists the messages,
/// one per line (the text InvalidArgument always had).
class OptionError : public InvalidArgument {
 public:
  explicit OptionError(std::vector<OptionIssue> issues)
      : InvalidArgument(join(issues)), issues_(std::move(issues)) {}
  const std::vector<OptionIssue>& issues() const { return issues_; }

 private:
  static std::string join(const std::vector<OptionIssue>& issues) {
    std::string msg;
    for (const auto& i : issues) msg += (msg.empty() ? "" : "\n") + i.message;
    return msg;
  }
  std::vector<OptionIssue> issues_;
};

/// A rule as validate() states it: scope.field and the rule text ("> 0", "in [1, 100]",
/// "must be > stop_radius_m (the arrival hysteresis)").
struct OptionRule {
  std::string scope;
  std::string field;
  std::string rule;
  std::string option() const { return detail::option_name(scope, field); }
};

namespace detail {
inline thread_local std::vector<OptionRule>* option_rule_sink = nullptr;
}  // namespace detail

/// While alive (on this thread), every OptionChecker records the rules it is asked to check and
/// throw_if_any() does not throw: `RuleRecording r; Options{}.validate(); r.rules()` lists the
/// rules of the options struct (those on the paths the given values take).
class RuleRecording {
 public:
  RuleRecording() : previous_(detail::option_rule_sink) { detail::option_rule_sink = &rules_; }
  ~RuleRecording() { detail::option_rule_sink = previous_; }
  RuleRecording(const RuleRecording&) = delete;
  RuleRecording& operator=(const RuleRecording&) = delete;
  const std::vector<OptionRule>& rules() const { return rules_; }

 private:
  std::vector<OptionRule> rules_;
  std::vector<OptionRule>* previous_;
};

/// A bound that is not a constant — another option or a quantity derived from the options — with
/// the name the rule is stated by: `c.lt("fov_margin_rad", m, bound(half_fov, "half the field of
/// view"))` records "< half the field of view" and, when broken, says "must be < half the field of
/// view (0.4618)". A rule's text then does not depend on the values it was recorded with.
template <class T>
struct NamedBound {
  T value;
  std::string name;
};
template <class T>
NamedBound<T> bound(T value, std::string name) {
  return {value, std::move(name)};
}

/// Collects broken rules of one options struct; throw_if_any() reports them all at once.
class OptionChecker {
 public:
  explicit OptionChecker(std::string scope) : scope_(std::move(scope)) {}

  template <class T>
  OptionChecker& ge(const std::string& field, T v, T lo) {
    return check(field, v, v >= lo, ">= " + str(lo));
  }
  template <class T>
  OptionChecker& gt(const std::string& field, T v, T lo) {
    return check(field, v, v > lo, "> " + str(lo));
  }
  template <class T>
  OptionChecker& le(const std::string& field, T v, T hi) {
    return check(field, v, v <= hi, "<= " + str(hi));
  }
  template <class T>
  OptionChecker& lt(const std::string& field, T v, T hi) {
    return check(field, v, v < hi, "< " + str(hi));
  }
  /// The same against a named bound (see NamedBound): the rule names the bound, the message of a
  /// broken rule adds its value.
  template <class T>
  OptionChecker& ge(const std::string& field, T v, const NamedBound<T>& lo) {
    return check_named(field, v, v >= lo.value, ">= ", lo);
  }
  template <class T>
  OptionChecker& gt(const std::string& field, T v, const NamedBound<T>& lo) {
    return check_named(field, v, v > lo.value, "> ", lo);
  }
  template <class T>
  OptionChecker& le(const std::string& field, T v, const NamedBound<T>& hi) {
    return check_named(field, v, v <= hi.value, "<= ", hi);
  }
  template <class T>
  OptionChecker& lt(const std::string& field, T v, const NamedBound<T>& hi) {
    return check_named(field, v, v < hi.value, "< ", hi);
  }
  /// lo <= v <= hi
  template <class T>
  OptionChecker& in(const std::string& field, T v, T lo, T hi) {
    return check(field, v, v >= lo && v <= hi, "in [" + str(lo) + ", " + str(hi) + "]");
  }
  /// lo < v <= hi
  template <class T>
  OptionChecker& in_open_closed(const std::string& field, T v, T lo, T hi) {
    return check(field, v, v > lo && v <= hi, "in (" + str(lo) + ", " + str(hi) + "]");
  }
  /// lo <= v < hi
  template <class T>
  OptionChecker& in_closed_open(const std::string& field, T v, T lo, T hi) {
    return check(field, v, v >= lo && v < hi, "in [" + str(lo) + ", " + str(hi) + ")");
  }
  /// lo < v < hi
  template <class T>
  OptionChecker& in_open(const std::string& field, T v, T lo, T hi) {
    return check(field, v, v > lo && v < hi, "in (" + str(lo) + ", " + str(hi) + ")");
  }
  /// Every element lo <= v[i] <= hi (reported as field[i]).
  template <class T>
  OptionChecker& each_in(const std::string& field, const std::vector<T>& v, T lo, T hi) {
    const std::string rule = "in [" + str(lo) + ", " + str(hi) + "]";
    record(field, "each " + rule);
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!(v[i] >= lo && v[i] <= hi))
        fail(field + "[" + std::to_string(i) + "]", v[i], "must be " + rule);
    }
    return *this;
  }
  /// Every element v[i] >= lo.
  template <class T>
  OptionChecker& each_ge(const std::string& field, const std::vector<T>& v, T lo) {
    const std::string rule = ">= " + str(lo);
    record(field, "each " + rule);
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!(v[i] >= lo)) fail(field + "[" + std::to_string(i) + "]", v[i], "must be " + rule);
    }
    return *this;
  }
  /// Every element v[i] > lo.
  template <class T>
  OptionChecker& each_gt(const std::string& field, const std::vector<T>& v, T lo) {
    const std::string rule = "> " + str(lo);
    record(field, "each " + rule);
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!(v[i] > lo)) fail(field + "[" + std::to_string(i) + "]", v[i], "must be " + rule);
    }
    return *this;
  }
  /// Not a rule users set (parsing already refuses non-finite numbers): not recorded.
  OptionChecker& finite(const std::string& field, double v) {
    if (!std::isfinite(v)) fail(field, v, "must be finite");
    return *this;
  }
  /// A rule in words ("must name the robot", "must be > stop_radius_m"). The words are what
  /// `encircle components` prints, so they must not depend on the values: what the values were
  /// goes into the overload's detail.
  OptionChecker& require(bool ok, const std::string& field, const std::string& rule) {
    record(field, rule);
    if (!ok) issues_.push_back({scope_, field, scope_ + "." + field + ": " + rule});
    return *this;
  }
  /// A rule in words and what broke it: `rule` is recorded and printed ("must be empty or one of
  /// neighbours"); `detail` ("'r3' is not", "not entry 2") is added only to the message of a
  /// broken rule: "orbit_controller.neighbour: must be empty or one of neighbours ('r3' is not)".
  OptionChecker& require(bool ok, const std::string& field, const std::string& rule,
                         const std::string& detail) {
    record(field, rule);
    if (!ok)
      issues_.push_back({scope_, field, scope_ + "." + field + ": " + rule + " (" + detail + ")"});
    return *this;
  }

  /// Runs another options struct's validate() (`[&] { core.validate(); }`) and keeps its broken
  /// rules with these, so one error lists both.
  template <class F>
  OptionChecker& nested(F&& validate) {
    try {
      validate();
    } catch (const OptionError& e) {
      issues_.insert(issues_.end(), e.issues().begin(), e.issues().end());
    }
    return *this;
  }

  bool ok() const { return issues_.empty(); }
  /// The messages, one per broken rule.
  std::vector<std::string> errors() const {
    std::vector<std::string> out;
    for (const auto& i : issues_) out.push_back(i.message);
    return out;
  }
  const std::vector<OptionIssue>& issues() const { return issues_; }
  /// Throws OptionError listing every broken rule, one per line (not while a RuleRecording is
  /// alive: it records rules, it does not judge values).
  void throw_if_any() const {
    if (issues_.empty() || detail::option_rule_sink) return;
    throw OptionError(issues_);
  }

 private:
  template <class T>
  static std::string str(T v) {
    std::ostringstream os;
    os << v;
    return os.str();
  }
  template <class T>
  OptionChecker& check(const std::string& field, T v, bool ok, const std::string& rule) {
    record(field, rule);
    if (!ok) fail(field, v, "must be " + rule);
    return *this;
  }
  template <class T>
  OptionChecker& check_named(const std::string& field, T v, bool ok, const char* op,
                             const NamedBound<T>& b) {
    record(field, op + b.name);
    if (!ok) fail(field, v, "must be " + (op + b.name) + " (" + str(b.value) + ")");
    return *this;
  }
  void record(const std::string& field, const std::string& rule) const {
    if (detail::option_rule_sink) detail::option_rule_sink->push_back({scope_, field, rule});
  }
  template <class T>
  void fail(const std::string& field, T v, const std::string& rule) {
    issues_.push_back({scope_, field, scope_ + "." + field + " = " + str(v) + ": " + rule});
  }
  std::string scope_;
  std::vector<OptionIssue> issues_;
};

}  // namespace encircle
