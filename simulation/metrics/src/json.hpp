#pragma once
/// @file
/// A minimal JSON value, parser and writer for summary.json (private to metrics_core; no JSON
/// library dependency). The parser reports "source:line:col: what" through FormatError.
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace encircle::metrics::json {

/// One parsed JSON value with the position it started at.
struct Value {
  enum class Kind { kNull, kBool, kNumber, kString, kArray, kObject };
  Kind kind = Kind::kNull;
  bool boolean = false;
  double number = 0.0;
  std::string string;
  std::vector<Value> array;
  std::vector<std::pair<std::string, Value>> object;  ///< in file order, keys unique
  int line = 1;
  int column = 1;

  /// The member `key` of an object, or nullptr.
  const Value* find(std::string_view key) const;
};

/// Name of a kind for messages ("number", "object", ...).
const char* kind_name(Value::Kind kind);

/// Parses one JSON document (RFC 8259; nesting depth <= 64). Throws FormatError.
Value parse(std::string_view text, const std::string& source);

/// Appends `s` as a JSON string literal (quoted, escaped).
void append_string(std::string& out, std::string_view s);
/// Appends a number in shortest round-trip form; NaN and infinities as null.
void append_number(std::string& out, double v);

/// Streaming writer with two-space indentation; commas are inserted automatically.
class Writer {
 public:
  Writer& begin_object();
  Writer& end_object();
  Writer& begin_array();
  Writer& end_array();
  Writer& key(std::string_view k);
  Writer& value(double v);
  Writer& value(bool v);
  Writer& value(std::string_view v);
  Writer& value(const char* v) { return value(std::string_view(v)); }
  Writer& null();
  /// The document, newline-terminated.
  std::string str() const { return out_ + "\n"; }

 private:
  void before_value();
  void newline();
  void close(char bracket);
  std::string out_;
  std::vector<bool> first_;  ///< per open container: no element written yet
  bool after_key_ = false;
};

}  // namespace encircle::metrics::json
