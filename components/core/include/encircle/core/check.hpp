#pragma once
/// @file
/// Option validation in the style of ceres' OPTION_GE: one function per options struct collects
/// every broken rule, each naming the field ("orbit_controller.desired_ratio = 1.4: must be in
/// (0, 1]"). Libraries never exit(); they return or throw these messages.
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace encircle {

/// Thrown when options or inputs break a documented rule; what() names the field and the rule.
class InvalidArgument : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Collects broken rules of one options struct; throw_if_any() reports them all at once.
class OptionChecker {
 public:
  explicit OptionChecker(std::string scope) : scope_(std::move(scope)) {}

  template <class T>
  OptionChecker& ge(const char* field, T v, T lo) {
    if (!(v >= lo)) fail(field, v, "must be >= " + str(lo));
    return *this;
  }
  template <class T>
  OptionChecker& gt(const char* field, T v, T lo) {
    if (!(v > lo)) fail(field, v, "must be > " + str(lo));
    return *this;
  }
  template <class T>
  OptionChecker& le(const char* field, T v, T hi) {
    if (!(v <= hi)) fail(field, v, "must be <= " + str(hi));
    return *this;
  }
  template <class T>
  OptionChecker& lt(const char* field, T v, T hi) {
    if (!(v < hi)) fail(field, v, "must be < " + str(hi));
    return *this;
  }
  /// lo <= v <= hi
  template <class T>
  OptionChecker& in(const char* field, T v, T lo, T hi) {
    if (!(v >= lo && v <= hi)) fail(field, v, "must be in [" + str(lo) + ", " + str(hi) + "]");
    return *this;
  }
  OptionChecker& finite(const char* field, double v) {
    if (!std::isfinite(v)) fail(field, v, "must be finite");
    return *this;
  }
  OptionChecker& require(bool ok, const char* field, const std::string& rule) {
    if (!ok) errors_.push_back(scope_ + "." + field + ": " + rule);
    return *this;
  }

  bool ok() const { return errors_.empty(); }
  const std::vector<std::string>& errors() const { return errors_; }
  /// Throws InvalidArgument listing every broken rule, one per line.
  void throw_if_any() const {
    if (errors_.empty()) return;
    std::string msg;
    for (const auto& e : errors_) msg += (msg.empty() ? "" : "\n") + e;
    throw InvalidArgument(msg);
  }

 private:
  template <class T>
  static std::string str(T v) {
    std::ostringstream os;
    os << v;
    return os.str();
  }
  template <class T>
  void fail(const char* field, T v, const std::string& rule) {
    errors_.push_back(scope_ + "." + field + " = " + str(v) + ": " + rule);
  }
  std::string scope_;
  std::vector<std::string> errors_;
};

}  // namespace encircle
