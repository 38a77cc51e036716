#pragma once
/// @file
/// CdrDecoder: reads a serialized sample of a TypeRegistry struct without generated code, for
/// `encircle echo`, the recorder (sequence numbers and stamps for loss / age measurements) and
/// recording validation. Input is the DDS serialized payload as recorded: a 4-byte encapsulation
/// header (0x00 0x01 = CDR little endian, 0x00 0x00 = CDR big endian, 2 option bytes) followed by
/// plain CDR (XCDR1): natural alignment relative to the first byte after the header (8-byte types
/// to 8), strings as uint32 length (with the NUL) + bytes, sequences as uint32 count + elements,
/// arrays inline, booleans one byte, nested structs inline. Every read is bounds-checked: a
/// truncated or garbled buffer is a CdrError naming the field path and byte offset.
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "encircle/introspection/types.hpp"

namespace encircle::introspection {

class TypeRegistry;

/// A sample that does not decode as its type. offset counts from the first byte of the buffer
/// (the encapsulation header), path is "frames[2].header.frame_id" ("" for the whole sample).
class CdrError : public std::runtime_error {
 public:
  CdrError(std::string type_name, std::string path, std::size_t offset, const std::string& message);
  const std::string& type_name() const { return type_name_; }
  const std::string& path() const { return path_; }
  std::size_t offset() const { return offset_; }
  /// The message without the type / path / offset prefix.
  const std::string& message() const { return message_; }

 private:
  std::string type_name_;
  std::string path_;
  std::size_t offset_;
  std::string message_;
};

/// How to_yaml() abbreviates long data. kUnlimited shows everything.
struct PrintOptions {
  static constexpr std::size_t kUnlimited = std::numeric_limits<std::size_t>::max();
  std::size_t max_byte_elements =
      16;  ///< elements shown of octet / uint8 / int8 / char sequences and arrays
  std::size_t max_elements = 64;       ///< elements shown of any other sequence or array
  std::size_t max_string_bytes = 256;  ///< bytes shown of a string
  /// Throws encircle::InvalidArgument naming the field if a limit is 0.
  void validate() const;
};

/// A scalar read from a sample: integers keep their sign class, floats are double, strings and
/// chars are std::string.
struct FieldValue {
  std::variant<bool, std::int64_t, std::uint64_t, double, std::string> value;
  /// The value as int64; throws encircle::InvalidArgument if it is not an integer or does not fit.
  std::int64_t as_int64() const;
  /// The value as uint64; throws encircle::InvalidArgument if not a non-negative integer.
  std::uint64_t as_uint64() const;
  /// The value as double (integers converted, bools 0/1); throws for strings.
  double as_double() const;
  /// The string value; throws encircle::InvalidArgument for non-strings.
  const std::string& as_string() const;
  /// YAML-style text of the value (as to_yaml() prints it).
  std::string str() const;
};

/// A compiled field path ("header.stamp.sec", "frames[0].header.seq"); from CdrDecoder::path().
struct FieldPath {
  struct Step {
    int field = -1;           ///< field index in the struct, or -1 for an element index
    std::uint32_t index = 0;  ///< element index (sequence or array)
  };
  std::string text;
  std::vector<Step> steps;
  TypeSpec leaf;  ///< type of the value the path names (a primitive or string)
};

/// Decodes samples of one struct type. Holds the type nodes (the registry may go away). Immutable
/// and thread-safe.
class CdrDecoder {
 public:
  /// Throws encircle::InvalidArgument if the registry has no such type.
  CdrDecoder(const TypeRegistry& registry, std::string_view type_name);
  explicit CdrDecoder(std::shared_ptr<const StructType> type);

  const StructType& type() const { return *type_; }

  /// Checks the whole sample (header, bounds, string terminators, boolean values, trailing bytes);
  /// returns the first problem, or nullopt when the sample decodes as this type.
  std::optional<CdrError> validate(std::span<const std::uint8_t> sample) const;
  /// Number of bytes the sample's CDR occupies (header included, trailing padding excluded);
  /// throws CdrError if it does not decode.
  std::size_t decoded_size(std::span<const std::uint8_t> sample) const;

  /// The sample as YAML-like text (valid YAML: field: value lines, nested structs indented,
  /// sequences of scalars in [flow] style, long data abbreviated with a # comment). Throws
  /// CdrError.
  std::string to_yaml(std::span<const std::uint8_t> sample, const PrintOptions& options = {}) const;

  /// Compiles "a.b[3].c"; throws encircle::InvalidArgument naming the path and the bad step (no
  /// such field, index into a non-container, path ends at a struct or container).
  FieldPath path(std::string_view dotted) const;
  /// The value at `path` in the sample. Throws CdrError if the sample is truncated / garbled before
  /// the value, or the index is beyond the sequence length.
  FieldValue extract(std::span<const std::uint8_t> sample, const FieldPath& path) const;
  /// Convenience: path() + extract().
  FieldValue extract(std::span<const std::uint8_t> sample, std::string_view dotted) const;

 private:
  std::shared_ptr<const StructType> type_;
};

}  // namespace encircle::introspection
