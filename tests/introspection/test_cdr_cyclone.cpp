// Every type of idl/*.idl, filled through its idlc-generated C struct, serialized by Cyclone's own
// CDR writer, must decode field for field to the values put in (extract() and to_yaml()), and every
// truncation / corruption must be a clean CdrError.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <map>
#include <random>
#include <set>

#include "c_sample.hpp"
#include "dds/dds.h"
#include "encircle/introspection/cdr.hpp"
#include "encircle/introspection/type_registry.hpp"
#include "idl_descriptors.inc"

namespace encircle::introspection {
namespace {

using testing::c_layout;
using testing::CSample;
using testing::cyclone_serialize;

constexpr int kTrialsPerType = 12;  // random samples per type and byte order
constexpr int kFlipTrialsPerType = 200;

/// Every descriptor idlc generated for idl/*.idl, by DDS type name (listed at build time).
const std::map<std::string, const dds_topic_descriptor_t*>& descriptors() {
  static const auto m = [] {
    std::map<std::string, const dds_topic_descriptor_t*> out;
    for (const auto* d : testing::kDescriptors) out.emplace(d->m_typename, d);
    return out;
  }();
  return m;
}

const TypeRegistry& registry() {
  static const TypeRegistry r = TypeRegistry::from_paths({ENCIRCLE_SOURCE_DIR "/idl"});
  return r;
}

/// The YAML node a sample path ("frames[1].header.seq") names.
YAML::Node node_at(YAML::Node root, const std::string& path) {
  YAML::Node n;
  n.reset(root);  // Node::operator= would assign into the referenced node
  std::size_t i = 0;
  while (i < path.size()) {
    if (path[i] == '.') ++i;
    if (path[i] == '[') {
      const auto close = path.find(']', i);
      n.reset(n[std::stoul(path.substr(i + 1, close - i - 1))]);
      i = close + 1;
      continue;
    }
    std::size_t end = i;
    while (end < path.size() && path[end] != '.' && path[end] != '[') ++end;
    n.reset(n[path.substr(i, end - i)]);
    i = end;
  }
  return n;
}

void expect_yaml_value(const YAML::Node& n, const FieldValue& v, const std::string& path,
                       bool float32) {
  ASSERT_TRUE(n.IsDefined() && n.IsScalar()) << path;
  if (const auto* b = std::get_if<bool>(&v.value)) {
    EXPECT_EQ(n.as<bool>(), *b) << path;
  } else if (const auto* i = std::get_if<std::int64_t>(&v.value)) {
    EXPECT_EQ(n.as<std::int64_t>(), *i) << path;
  } else if (const auto* u = std::get_if<std::uint64_t>(&v.value)) {
    EXPECT_EQ(n.as<std::uint64_t>(), *u) << path << " = " << n.Scalar();
  } else if (const auto* d = std::get_if<double>(&v.value)) {
    // float32 prints as the shortest text that reads back as the same float.
    if (float32) {
      EXPECT_EQ(static_cast<float>(n.as<double>()), static_cast<float>(*d))
          << path << " = " << n.Scalar();
    } else {
      EXPECT_EQ(n.as<double>(), *d) << path << " = " << n.Scalar();
    }
  } else {
    EXPECT_EQ(n.as<std::string>(), std::get<std::string>(v.value)) << path;
  }
}

TEST(CdrCyclone, EveryIdlTypeHasAGeneratedDescriptor) {
  // The table above must list every struct of idl/*.idl, so "every type" below means every type.
  std::set<std::string> in_table;
  for (const auto& [name, desc] : descriptors()) {
    in_table.insert(name);
    EXPECT_EQ(std::string(desc->m_typename), name);
  }
  for (const auto& name : registry().type_names())
    EXPECT_TRUE(in_table.count(name)) << name << " missing from the table";
  EXPECT_EQ(in_table.size(), registry().size());
}

TEST(CdrCyclone, CLayoutOfTheFillerMatchesIdlc) {
  // The sample filler lays C structs out from the registry; idlc's sizeof / alignof must agree.
  for (const auto& [name, desc] : descriptors()) {
    const auto l = c_layout(*registry().at(name));
    EXPECT_EQ(l.size, desc->m_size) << name;
    EXPECT_EQ(l.align, desc->m_align) << name;
  }
}

TEST(CdrCyclone, ExtractReturnsEveryLeafOfEveryTypeInBothByteOrders) {
  for (const auto& [name, desc] : descriptors()) {
    const CdrDecoder dec(registry(), name);
    for (int trial = 0; trial < kTrialsPerType; ++trial) {
      std::mt19937 rng(static_cast<std::uint32_t>(1000 + trial));
      const CSample sample(registry().at(name), rng);
      for (const bool le : {true, false}) {
        const auto bytes = cyclone_serialize(*desc, sample.data(), le);
        const auto err = dec.validate(bytes);
        ASSERT_FALSE(err) << name << ": " << err->what();
        // Cyclone writes no trailing padding here, so the decoded size is the whole buffer.
        EXPECT_EQ(dec.decoded_size(bytes), bytes.size()) << name;
        for (const auto& [path, value] : sample.leaves()) {
          const FieldValue got = dec.extract(bytes, path);
          EXPECT_EQ(got.value, value.value) << name << "." << path << (le ? " LE" : " BE")
                                            << ": got " << got.str() << " want " << value.str();
        }
      }
    }
  }
}

TEST(CdrCyclone, YamlOfEveryTypeParsesBackToTheValuesPutIn) {
  PrintOptions all;
  all.max_byte_elements = PrintOptions::kUnlimited;
  all.max_elements = PrintOptions::kUnlimited;
  all.max_string_bytes = PrintOptions::kUnlimited;
  for (const auto& [name, desc] : descriptors()) {
    const CdrDecoder dec(registry(), name);
    for (int trial = 0; trial < kTrialsPerType; ++trial) {
      std::mt19937 rng(static_cast<std::uint32_t>(2000 + trial));
      const CSample sample(registry().at(name), rng);
      const auto bytes = cyclone_serialize(*desc, sample.data());
      const std::string text = dec.to_yaml(bytes, all);
      YAML::Node root;
      ASSERT_NO_THROW(root = YAML::Load(text)) << name << ":\n" << text;
      for (const auto& [path, value] : sample.leaves()) {
        const bool float32 = dec.path(path).leaf.primitive == Primitive::kFloat32 &&
                             dec.path(path).leaf.kind == TypeSpec::Kind::kPrimitive;
        expect_yaml_value(node_at(root, path), value, name + "." + path, float32);
      }
      for (const auto& [path, n] : sample.containers()) {
        const YAML::Node c = node_at(root, path);
        ASSERT_TRUE(c.IsSequence()) << name << "." << path << ":\n" << text;
        EXPECT_EQ(c.size(), n) << name << "." << path;
      }
    }
  }
}

TEST(CdrCyclone, EveryTruncationOfEveryTypeIsACleanError) {
  for (const auto& [name, desc] : descriptors()) {
    const CdrDecoder dec(registry(), name);
    std::mt19937 rng(7);
    const CSample sample(registry().at(name), rng);
    const auto bytes = cyclone_serialize(*desc, sample.data());
    for (std::size_t len = 0; len < bytes.size(); ++len) {
      const std::vector<std::uint8_t> cut(bytes.begin(),
                                          bytes.begin() + static_cast<std::ptrdiff_t>(len));
      const auto err = dec.validate(cut);
      ASSERT_TRUE(err) << name << " cut at " << len << " decoded without error";
      EXPECT_LE(err->offset(), len) << name << ": " << err->what();
      EXPECT_NE(std::string(err->what()).find(name), std::string::npos) << err->what();
      EXPECT_THROW(dec.to_yaml(cut), CdrError) << name << " cut at " << len;
    }
  }
}

TEST(CdrCyclone, RandomByteFlipsAreEitherValidOrACleanError) {
  // Property: a garbled buffer never reads out of bounds, and validate() agrees with to_yaml().
  for (const auto& [name, desc] : descriptors()) {
    const CdrDecoder dec(registry(), name);
    std::mt19937 rng(11);
    const CSample sample(registry().at(name), rng);
    const auto bytes = cyclone_serialize(*desc, sample.data());
    for (int trial = 0; trial < kFlipTrialsPerType; ++trial) {
      auto garbled = bytes;
      std::uniform_int_distribution<std::size_t> at(4, garbled.size() - 1);
      const int flips = 1 + trial % 4;
      for (int k = 0; k < flips; ++k)
        garbled[at(rng)] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
      const auto err = dec.validate(garbled);
      if (err) {
        EXPECT_LE(err->offset(), garbled.size());
        EXPECT_THROW(dec.to_yaml(garbled), CdrError);
      } else {
        EXPECT_NO_THROW(dec.to_yaml(garbled)) << name;
      }
    }
  }
}

TEST(CdrCyclone, EmbeddedSchemaIdlDecodesLikeTheSourceFiles) {
  // A recording stores schema_idl(T); decoding with a registry built from only that text must give
  // the same YAML as the registry built from idl/*.idl.
  for (const auto& [name, desc] : descriptors()) {
    const TypeRegistry embedded =
        TypeRegistry::from_text(registry().schema_idl(name), "<schema " + name + ">");
    ASSERT_TRUE(embedded.find(name)) << name;
    EXPECT_TRUE(same_structure(*embedded.at(name), *registry().at(name))) << name;
    std::mt19937 rng(3);
    const CSample sample(registry().at(name), rng);
    const auto bytes = cyclone_serialize(*desc, sample.data());
    EXPECT_EQ(CdrDecoder(embedded, name).to_yaml(bytes),
              CdrDecoder(registry(), name).to_yaml(bytes))
        << name;
  }
}

}  // namespace
}  // namespace encircle::introspection
