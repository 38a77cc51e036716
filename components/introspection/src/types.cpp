#include "encircle/introspection/types.hpp"

#include <charconv>
#include <cstdio>

namespace encircle::introspection {

std::string SourceLocation::str() const {
  return file + ":" + std::to_string(line) + ":" + std::to_string(column);
}

std::size_t primitive_size(Primitive p) {
  switch (p) {
    case Primitive::kBool:
    case Primitive::kOctet:
    case Primitive::kChar:
    case Primitive::kInt8:
    case Primitive::kUInt8:
      return 1;
    case Primitive::kInt16:
    case Primitive::kUInt16:
      return 2;
    case Primitive::kInt32:
    case Primitive::kUInt32:
    case Primitive::kFloat32:
      return 4;
    case Primitive::kInt64:
    case Primitive::kUInt64:
    case Primitive::kFloat64:
      return 8;
  }
  return 1;
}

std::string_view primitive_name(Primitive p) {
  switch (p) {
    case Primitive::kBool:
      return "boolean";
    case Primitive::kOctet:
      return "octet";
    case Primitive::kChar:
      return "char";
    case Primitive::kInt8:
      return "int8";
    case Primitive::kUInt8:
      return "uint8";
    case Primitive::kInt16:
      return "int16";
    case Primitive::kUInt16:
      return "uint16";
    case Primitive::kInt32:
      return "int32";
    case Primitive::kUInt32:
      return "uint32";
    case Primitive::kInt64:
      return "int64";
    case Primitive::kUInt64:
      return "uint64";
    case Primitive::kFloat32:
      return "float";
    case Primitive::kFloat64:
      return "double";
  }
  return "?";
}

bool TypeSpec::is_byte() const {
  return kind == Kind::kPrimitive &&
         (primitive == Primitive::kOctet || primitive == Primitive::kUInt8 ||
          primitive == Primitive::kInt8 || primitive == Primitive::kChar);
}

std::string TypeSpec::idl_name() const {
  switch (kind) {
    case Kind::kPrimitive:
      return std::string(primitive_name(primitive));
    case Kind::kString:
      return "string";
    case Kind::kSequence:
      return "sequence<" + element->idl_name() + ">";
    case Kind::kArray:
      return element->idl_name() + "[" + std::to_string(array_length) + "]";
    case Kind::kStruct:
      return struct_type->name;
  }
  return "?";
}

int StructType::field_index(std::string_view field_name) const {
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (fields[i].name == field_name) return static_cast<int>(i);
  }
  return -1;
}

std::string_view StructType::short_name() const {
  const auto pos = name.rfind("::");
  return pos == std::string::npos ? std::string_view(name) : std::string_view(name).substr(pos + 2);
}

std::string_view StructType::module_name() const {
  const auto pos = name.rfind("::");
  return pos == std::string::npos ? std::string_view() : std::string_view(name).substr(0, pos);
}

bool same_structure(const TypeSpec& a, const TypeSpec& b) {
  if (a.kind != b.kind) return false;
  switch (a.kind) {
    case TypeSpec::Kind::kPrimitive:
      return a.primitive == b.primitive;
    case TypeSpec::Kind::kString:
      return true;
    case TypeSpec::Kind::kSequence:
      return same_structure(*a.element, *b.element);
    case TypeSpec::Kind::kArray:
      return a.array_length == b.array_length && same_structure(*a.element, *b.element);
    case TypeSpec::Kind::kStruct:
      return same_structure(*a.struct_type, *b.struct_type);
  }
  return false;
}

bool same_structure(const StructType& a, const StructType& b) {
  if (&a == &b) return true;
  if (a.name != b.name || a.fields.size() != b.fields.size()) return false;
  for (std::size_t i = 0; i < a.fields.size(); ++i) {
    if (a.fields[i].name != b.fields[i].name) return false;
    if (!same_structure(a.fields[i].type, b.fields[i].type)) return false;
  }
  return true;
}

namespace {
std::string escape_idl_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20 || u >= 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", u);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}
}  // namespace

std::string Constant::literal() const {
  struct Visitor {
    const Constant& c;
    std::string operator()(bool v) const { return v ? "TRUE" : "FALSE"; }
    std::string operator()(std::int64_t v) const { return std::to_string(v); }
    std::string operator()(std::uint64_t v) const { return std::to_string(v); }
    std::string operator()(double v) const {
      char buf[64];
      auto r = std::to_chars(buf, buf + sizeof buf, v);
      std::string s(buf, r.ptr);
      if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
      return s;
    }
    std::string operator()(const std::string& v) const {
      if (c.type.kind == TypeSpec::Kind::kPrimitive && c.type.primitive == Primitive::kChar) {
        std::string e = escape_idl_string(v);
        e.front() = '\'';
        e.back() = '\'';
        return e;
      }
      return escape_idl_string(v);
    }
  };
  return std::visit(Visitor{*this}, value);
}

}  // namespace encircle::introspection
