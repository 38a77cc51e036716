#include "c_sample.hpp"

#include <cstring>
#include <stdexcept>

#include "dds/dds.h"
#include "dds/ddsi/ddsi_cdrstream.h"

namespace encircle::introspection::testing {

namespace {
constexpr std::size_t kPointer = sizeof(void*);
constexpr std::size_t kSequenceSize =
    24;  // uint32 _maximum, uint32 _length, T* _buffer, bool _release (+pad)
std::size_t round_up(std::size_t v, std::size_t a) {
  return (v + a - 1) / a * a;
}
}  // namespace

CLayout c_layout(const TypeSpec& t) {
  switch (t.kind) {
    case TypeSpec::Kind::kPrimitive: {
      const std::size_t s = primitive_size(t.primitive);
      return {s, s};
    }
    case TypeSpec::Kind::kString:
      return {kPointer, kPointer};
    case TypeSpec::Kind::kSequence:
      return {kSequenceSize, kPointer};
    case TypeSpec::Kind::kArray: {
      const CLayout e = c_layout(*t.element);
      return {e.size * t.array_length, e.align};
    }
    case TypeSpec::Kind::kStruct:
      return c_layout(*t.struct_type);
  }
  return {};
}

std::vector<std::size_t> c_field_offsets(const StructType& s) {
  std::vector<std::size_t> out;
  std::size_t off = 0;
  for (const auto& f : s.fields) {
    const CLayout l = c_layout(f.type);
    off = round_up(off, l.align);
    out.push_back(off);
    off += l.size;
  }
  return out;
}

CLayout c_layout(const StructType& s) {
  std::size_t off = 0;
  std::size_t align = 1;
  for (const auto& f : s.fields) {
    const CLayout l = c_layout(f.type);
    off = round_up(off, l.align) + l.size;
    align = std::max(align, l.align);
  }
  return {round_up(off, align), align};
}

CSample::CSample(std::shared_ptr<const StructType> type, std::mt19937& rng,
                 std::uint32_t max_sequence)
    : type_(std::move(type)), rng_(rng), max_sequence_(max_sequence) {
  const CLayout l = c_layout(*type_);
  block_.reset(new unsigned char[l.size + 16]());
  unsigned char* base = block_.get();
  // new[] of unsigned char is aligned for max_align_t (16 on x86_64): enough for every C type here.
  fill_struct(*type_, base, "");
}

unsigned char* CSample::allocate(std::size_t size, std::size_t /*align*/) {
  owned_.emplace_back(new unsigned char[size == 0 ? 1 : size]());
  return owned_.back().get();
}

void CSample::fill_struct(const StructType& s, unsigned char* dst, const std::string& path) {
  const auto offsets = c_field_offsets(s);
  for (std::size_t i = 0; i < s.fields.size(); ++i) {
    const std::string p = path.empty() ? s.fields[i].name : path + "." + s.fields[i].name;
    fill_value(s.fields[i].type, dst + offsets[i], p);
  }
}

void CSample::fill_value(const TypeSpec& t, unsigned char* dst, const std::string& path) {
  switch (t.kind) {
    case TypeSpec::Kind::kPrimitive: {
      FieldValue v;
      auto put = [&](auto x) { std::memcpy(dst, &x, sizeof x); };
      std::uniform_int_distribution<std::uint64_t> u64;
      const std::uint64_t r = u64(rng_);
      switch (t.primitive) {
        case Primitive::kBool:
          put(static_cast<bool>(r & 1));
          v.value = static_cast<bool>(r & 1);
          break;
        case Primitive::kChar: {
          const char c = static_cast<char>(0x20 + r % 95);  // printable ASCII
          put(c);
          v.value = std::string(1, c);
          break;
        }
        case Primitive::kOctet:
        case Primitive::kUInt8:
          put(static_cast<std::uint8_t>(r));
          v.value = std::uint64_t{static_cast<std::uint8_t>(r)};
          break;
        case Primitive::kInt8:
          put(static_cast<std::int8_t>(r));
          v.value = std::int64_t{static_cast<std::int8_t>(r)};
          break;
        case Primitive::kInt16:
          put(static_cast<std::int16_t>(r));
          v.value = std::int64_t{static_cast<std::int16_t>(r)};
          break;
        case Primitive::kUInt16:
          put(static_cast<std::uint16_t>(r));
          v.value = std::uint64_t{static_cast<std::uint16_t>(r)};
          break;
        case Primitive::kInt32:
          put(static_cast<std::int32_t>(r));
          v.value = std::int64_t{static_cast<std::int32_t>(r)};
          break;
        case Primitive::kUInt32:
          put(static_cast<std::uint32_t>(r));
          v.value = std::uint64_t{static_cast<std::uint32_t>(r)};
          break;
        case Primitive::kInt64:
          put(static_cast<std::int64_t>(r));
          v.value = static_cast<std::int64_t>(r);
          break;
        case Primitive::kUInt64:
          put(r);
          v.value = r;
          break;
        case Primitive::kFloat32: {
          std::normal_distribution<float> n(0.f, 1000.f);
          const float f = n(rng_);
          put(f);
          v.value = static_cast<double>(f);
          break;
        }
        case Primitive::kFloat64: {
          std::normal_distribution<double> n(0.0, 1e6);
          const double d = n(rng_) * ((r & 1) ? 1e-9 : 1.0);
          put(d);
          v.value = d;
          break;
        }
      }
      leaves_.emplace_back(path, std::move(v));
      return;
    }
    case TypeSpec::Kind::kString: {
      // Characters that YAML and CDR printers must handle: quotes, backslash, '#', ':', UTF-8.
      static const std::vector<std::string> kPieces = {"a", "Z", "0", " ",        "\"", "\\", "#",
                                                       ":", "-", "/", "\xc3\xa9", "r1", "\t"};
      std::uniform_int_distribution<int> len(0, 8);
      std::uniform_int_distribution<std::size_t> pick(0, kPieces.size() - 1);
      std::string s;
      for (int n = len(rng_); n > 0; --n) s += kPieces[pick(rng_)];
      unsigned char* buf = allocate(s.size() + 1, 1);
      std::memcpy(buf, s.c_str(), s.size() + 1);
      char* p = reinterpret_cast<char*>(buf);
      std::memcpy(dst, &p, sizeof p);
      leaves_.emplace_back(path, FieldValue{s});
      return;
    }
    case TypeSpec::Kind::kArray: {
      containers_.emplace_back(path, t.array_length);
      const CLayout e = c_layout(*t.element);
      for (std::uint32_t i = 0; i < t.array_length; ++i) {
        fill_value(*t.element, dst + i * e.size, path + "[" + std::to_string(i) + "]");
      }
      return;
    }
    case TypeSpec::Kind::kSequence: {
      std::uniform_int_distribution<std::uint32_t> len(
          0, t.element->is_byte() ? 10 * max_sequence_ : max_sequence_);
      const std::uint32_t n = len(rng_);
      containers_.emplace_back(path, n);
      const CLayout e = c_layout(*t.element);
      unsigned char* buf = n ? allocate(e.size * n, e.align) : nullptr;
      for (std::uint32_t i = 0; i < n; ++i)
        fill_value(*t.element, buf + i * e.size, path + "[" + std::to_string(i) + "]");
      const std::uint32_t maximum = n;
      std::memcpy(dst + 0, &maximum, 4);
      std::memcpy(dst + 4, &n, 4);
      std::memcpy(dst + 8, &buf, sizeof buf);
      const bool release = false;
      std::memcpy(dst + 16, &release, 1);
      return;
    }
    case TypeSpec::Kind::kStruct:
      fill_struct(*t.struct_type, dst, path);
      return;
  }
}

std::vector<std::uint8_t> cyclone_serialize(const dds_topic_descriptor& desc, const void* sample,
                                            bool little_endian) {
  std::vector<std::uint8_t> out;
  if (little_endian) {
    dds_ostreamLE_t os;
    dds_ostreamLE_init(&os, 0, CDR_ENC_VERSION_1);
    dds_stream_writeLE(&os, static_cast<const char*>(sample), desc.m_ops);
    out = {0x00, 0x01, 0x00, 0x00};
    out.insert(out.end(), os.x.m_buffer, os.x.m_buffer + os.x.m_index);
    dds_ostreamLE_fini(&os);
  } else {
    dds_ostreamBE_t os;
    dds_ostreamBE_init(&os, 0, CDR_ENC_VERSION_1);
    dds_stream_writeBE(&os, static_cast<const char*>(sample), desc.m_ops);
    out = {0x00, 0x00, 0x00, 0x00};
    out.insert(out.end(), os.x.m_buffer, os.x.m_buffer + os.x.m_index);
    dds_ostreamBE_fini(&os);
  }
  return out;
}

}  // namespace encircle::introspection::testing
