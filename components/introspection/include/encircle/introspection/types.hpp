#pragma once
/// @file
/// The type model of encircle's IDL subset: @final structs of primitives, strings, sequences,
/// fixed arrays and nested structs, plus constants. Built by TypeRegistry (type_registry.hpp)
/// from IDL text; walked by CdrDecoder (cdr.hpp). Plain C++, no DDS.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace encircle::introspection {

/// Where a definition was read: file (or source name) and 1-based line / column.
struct SourceLocation {
  std::string file;
  int line = 0;
  int column = 0;
  /// "file:line:column"
  std::string str() const;
};

/// IDL primitive types. Octet and uint8 are kept apart (both 1 byte on the wire).
enum class Primitive : std::uint8_t {
  kBool,
  kOctet,
  kChar,
  kInt8,
  kUInt8,
  kInt16,
  kUInt16,
  kInt32,
  kUInt32,
  kInt64,
  kUInt64,
  kFloat32,
  kFloat64,
};

/// Size in bytes on the wire (XCDR1); also the alignment.
std::size_t primitive_size(Primitive p);
/// Canonical IDL 4 spelling ("uint32", "double", "boolean", "octet").
std::string_view primitive_name(Primitive p);

struct StructType;

/// The type of a field (or of a sequence / array element).
struct TypeSpec {
  enum class Kind : std::uint8_t { kPrimitive, kString, kSequence, kArray, kStruct };
  Kind kind = Kind::kPrimitive;
  Primitive primitive = Primitive::kBool;         ///< kind == kPrimitive
  std::uint32_t array_length = 0;                 ///< kind == kArray: number of elements
  std::shared_ptr<const TypeSpec> element;        ///< kind == kSequence or kArray
  std::shared_ptr<const StructType> struct_type;  ///< kind == kStruct

  bool is_scalar() const { return kind == Kind::kPrimitive || kind == Kind::kString; }
  /// True for a primitive of 1 byte that is data rather than a number: octet, uint8, int8, char.
  bool is_byte() const;
  /// IDL spelling: "uint32", "string", "sequence<uint8>", "double[9]",
  /// "std_msgs::msg::dds_::Header_".
  std::string idl_name() const;
};

/// One member of a struct.
struct Field {
  std::string name;
  TypeSpec type;
  std::string
      comment;  ///< the `//` comment on the member's line in the IDL (units, frames), trimmed
  SourceLocation location;
};

/// A @final struct. name is the fully scoped DDS type name
/// ("sensor_msgs::msg::dds_::CompressedImage_").
struct StructType {
  std::string name;
  std::vector<Field> fields;
  SourceLocation location;

  /// Index of the field called `field_name`, or -1.
  int field_index(std::string_view field_name) const;
  /// The last scope component ("CompressedImage_").
  std::string_view short_name() const;
  /// The enclosing modules ("sensor_msgs::msg::dds_"), empty at global scope.
  std::string_view module_name() const;
};

/// Structural equality: same fields (names and types, recursively); comments and locations ignored.
bool same_structure(const StructType& a, const StructType& b);
bool same_structure(const TypeSpec& a, const TypeSpec& b);

/// A `const` declaration. Integers are held as int64 or uint64 (per the declared type's sign).
struct Constant {
  std::string name;  ///< fully scoped ("encircle::msg::FEATURE_NEW")
  TypeSpec type;     ///< a primitive or string
  std::variant<bool, std::int64_t, std::uint64_t, double, std::string> value;
  SourceLocation location;
  /// The value as IDL literal text ("0", "1.5", "TRUE", "\"jpeg\"").
  std::string literal() const;
};

}  // namespace encircle::introspection
