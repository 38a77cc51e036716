#pragma once
// Internal to encircle::introspection: the bounds-checked XCDR1 walker shared by CdrDecoder
// (cdr.cpp) and the JSON codec (json.cpp). Layout rules in cdr.cpp's header comment.
#include <bit>
#include <cstdio>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "encircle/introspection/cdr.hpp"
#include "encircle/introspection/types.hpp"

namespace encircle::introspection::detail {

class Walker {
 public:
  Walker(const StructType& root, std::span<const std::uint8_t> data) : root_(root), data_(data) {
    if (data_.size() < 4) {
      fail(0, "buffer of " + std::to_string(data_.size()) +
                  " bytes is shorter than the 4-byte encapsulation header");
    }
    const unsigned id = (unsigned{data_[0]} << 8) | data_[1];
    switch (id) {
      case 0x0000:
        swap_ = std::endian::native != std::endian::big;
        break;
      case 0x0001:
        swap_ = std::endian::native != std::endian::little;
        break;
      case 0x0002:
      case 0x0003:
        fail(0,
             "parameter-list encapsulation (PL_CDR, @mutable types) is not supported: types must "
             "be @final");
      case 0x0006:
      case 0x0007:
      case 0x0008:
      case 0x0009:
      case 0x000a:
      case 0x000b:
        fail(0,
             "XCDR2 encapsulation is not supported: @final types are written as plain CDR (XCDR1)");
      default: {
        char buf[16];
        std::snprintf(buf, sizeof buf, "0x%02x 0x%02x", data_[0], data_[1]);
        fail(0, std::string("unknown encapsulation identifier ") + buf +
                    " (expected 0x00 0x01 CDR_LE or 0x00 0x00 CDR_BE)");
      }
    }
    pos_ = 4;
  }

  [[noreturn]] void fail(std::size_t offset, const std::string& message) const {
    throw CdrError(root_.name, path_string(), offset, message);
  }

  std::size_t pos() const { return pos_; }
  std::size_t size() const { return data_.size(); }

  void check_end() {
    const std::size_t left = data_.size() - pos_;
    if (left > 3) {
      fail(pos_,
           std::to_string(left) +
               " bytes left after the end of the sample (more than CDR's 0-3 padding bytes: a "
               "different type, or a corrupted length?)");
    }
  }

  // ---- reading -----------------------------------------------------------------------------
  void align(std::size_t a) {
    const std::size_t rel = pos_ - 4;
    const std::size_t pad = (a - rel % a) % a;
    if (pad > data_.size() - pos_)
      fail(pos_, "truncated: alignment padding runs past the end of the buffer");
    pos_ += pad;
  }

  const std::uint8_t* need(std::size_t n, const char* what) {
    if (n > data_.size() - pos_) {
      fail(pos_, std::string("truncated: ") + what + " needs " + std::to_string(n) +
                     " bytes, only " + std::to_string(data_.size() - pos_) + " remain");
    }
    const std::uint8_t* p = data_.data() + pos_;
    pos_ += n;
    return p;
  }

  template <class T>
  T raw(const std::uint8_t* p) const {
    T v;
    std::memcpy(&v, p, sizeof v);
    if (swap_ && sizeof(T) > 1) {
      auto* b = reinterpret_cast<unsigned char*>(&v);
      for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
    }
    return v;
  }

  std::uint32_t read_count(const char* what) {
    align(4);
    return raw<std::uint32_t>(need(4, what));
  }

  FieldValue read_primitive(Primitive p) {
    const std::size_t sz = primitive_size(p);
    align(sz);
    const std::size_t at = pos_;
    const std::uint8_t* b = need(sz, primitive_name_c(p));
    FieldValue v;
    switch (p) {
      case Primitive::kBool:
        if (*b > 1) fail(at, "boolean has value " + std::to_string(*b) + " (must be 0 or 1)");
        v.value = *b == 1;
        break;
      case Primitive::kChar:
        v.value = std::string(1, static_cast<char>(*b));
        break;
      case Primitive::kOctet:
      case Primitive::kUInt8:
        v.value = std::uint64_t{*b};
        break;
      case Primitive::kInt8:
        v.value = std::int64_t{static_cast<std::int8_t>(*b)};
        break;
      case Primitive::kInt16:
        v.value = std::int64_t{raw<std::int16_t>(b)};
        break;
      case Primitive::kUInt16:
        v.value = std::uint64_t{raw<std::uint16_t>(b)};
        break;
      case Primitive::kInt32:
        v.value = std::int64_t{raw<std::int32_t>(b)};
        break;
      case Primitive::kUInt32:
        v.value = std::uint64_t{raw<std::uint32_t>(b)};
        break;
      case Primitive::kInt64:
        v.value = std::int64_t{raw<std::int64_t>(b)};
        break;
      case Primitive::kUInt64:
        v.value = std::uint64_t{raw<std::uint64_t>(b)};
        break;
      case Primitive::kFloat32:
        v.value = static_cast<double>(raw<float>(b));
        break;
      case Primitive::kFloat64:
        v.value = raw<double>(b);
        break;
    }
    return v;
  }

  std::string_view read_string() {
    align(4);
    const std::size_t at = pos_;
    const std::uint32_t len = read_count("string length");
    if (len == 0) fail(at, "string length 0 (a CDR string's length includes its terminating NUL)");
    const std::size_t body = pos_;
    const std::uint8_t* p = need(len, "string");
    if (p[len - 1] != 0)
      fail(body + len - 1, "string of " + std::to_string(len) + " bytes is not NUL-terminated");
    // An IDL string is a C string: a NUL before the terminator would be read as a shorter string
    // by a C reader (Cyclone's generated code), and cannot be written back from JSON (json.cpp).
    if (const void* nul = std::memchr(p, 0, len - 1); nul != nullptr)
      fail(body + static_cast<std::size_t>(static_cast<const std::uint8_t*>(nul) - p),
           "string of " + std::to_string(len) + " bytes holds a NUL before its terminator");
    return std::string_view(reinterpret_cast<const char*>(p), len - 1);
  }

  static const char* primitive_name_c(Primitive p) { return primitive_name(p).data(); }

  /// Reads the count of a sequence and checks that `n` elements can fit in what remains.
  std::uint32_t read_sequence_count(const TypeSpec& elem) {
    align(4);
    const std::size_t at = pos_;
    const std::uint32_t n = read_count("sequence length");
    const std::size_t min_size = elem.kind == TypeSpec::Kind::kPrimitive
                                     ? primitive_size(elem.primitive)
                                 : elem.kind == TypeSpec::Kind::kString ? 5
                                                                        : 1;
    const std::size_t left = data_.size() - pos_;
    if (n > 0 && (static_cast<std::uint64_t>(n) * min_size > left)) {
      fail(at, "sequence length " + std::to_string(n) + " of " + elem.idl_name() +
                   " needs at least " + std::to_string(static_cast<std::uint64_t>(n) * min_size) +
                   " bytes, only " + std::to_string(left) + " remain");
    }
    return n;
  }

  /// Skips n primitive elements in one step (booleans are still checked).
  void skip_primitives(Primitive p, std::uint64_t n) {
    if (n == 0) return;
    const std::size_t sz = primitive_size(p);
    align(sz);
    const std::size_t at = pos_;
    if (n > (data_.size() - pos_) / sz) {
      fail(pos_, "truncated: " + std::to_string(n) + " x " + primitive_name_c(p) + " need " +
                     std::to_string(n * sz) + " bytes, only " +
                     std::to_string(data_.size() - pos_) + " remain");
    }
    const std::uint8_t* b = need(static_cast<std::size_t>(n * sz), "elements");
    if (p == Primitive::kBool) {
      for (std::size_t i = 0; i < n; ++i) {
        if (b[i] > 1) {
          push_index(static_cast<std::uint32_t>(i));
          fail(at + i, "boolean has value " + std::to_string(b[i]) + " (must be 0 or 1)");
        }
      }
    }
  }

  void skip(const TypeSpec& t) {
    switch (t.kind) {
      case TypeSpec::Kind::kPrimitive:
        if (t.primitive == Primitive::kBool) {
          read_primitive(t.primitive);
        } else {
          skip_primitives(t.primitive, 1);
        }
        return;
      case TypeSpec::Kind::kString:
        read_string();
        return;
      case TypeSpec::Kind::kSequence: {
        const std::uint32_t n = read_sequence_count(*t.element);
        skip_elements(*t.element, n);
        return;
      }
      case TypeSpec::Kind::kArray:
        skip_elements(*t.element, t.array_length);
        return;
      case TypeSpec::Kind::kStruct:
        skip_struct(*t.struct_type);
        return;
    }
  }

  void skip_elements(const TypeSpec& elem, std::uint64_t n, std::uint64_t first_index = 0) {
    if (elem.kind == TypeSpec::Kind::kPrimitive) {
      skip_primitives(elem.primitive, n);
      return;
    }
    for (std::uint64_t i = 0; i < n; ++i) {
      push_index(static_cast<std::uint32_t>(first_index + i));
      skip(elem);
      pop();
    }
  }

  void skip_struct(const StructType& s) {
    for (const auto& f : s.fields) {
      push_field(f.name);
      skip(f.type);
      pop();
    }
  }

  // ---- path ----------------------------------------------------------------------------------
  void push_field(const std::string& name) { path_.push_back(Seg{&name, 0}); }
  void push_index(std::uint32_t i) { path_.push_back(Seg{nullptr, i}); }
  void pop() { path_.pop_back(); }
  std::string path_string() const {
    std::string s;
    for (const auto& seg : path_) {
      if (seg.name) {
        if (!s.empty()) s += '.';
        s += *seg.name;
      } else {
        s += "[" + std::to_string(seg.index) + "]";
      }
    }
    return s;
  }

 private:
  struct Seg {
    const std::string* name;
    std::uint32_t index;
  };
  const StructType& root_;
  std::span<const std::uint8_t> data_;
  std::size_t pos_ = 0;
  bool swap_ = false;
  std::vector<Seg> path_;
};

}  // namespace encircle::introspection::detail
