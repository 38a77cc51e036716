// TypeRegistry: the IDL files of idl/, embedded schema text, and the error corpus (every error
// names file:line:column).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>

#include "encircle/core/check.hpp"
#include "encircle/introspection/type_registry.hpp"

namespace encircle::introspection {
namespace {

namespace fs = std::filesystem;

const TypeRegistry& registry() {
  static const TypeRegistry r = TypeRegistry::from_paths({ENCIRCLE_SOURCE_DIR "/idl"});
  return r;
}

/// Number of "@final struct" in idl/*.idl, counted on the text (independent of the parser).
std::size_t structs_in_idl_files() {
  std::size_t n = 0;
  const std::regex def(R"(@final\s+struct\s+\w+\s*\{)");
  for (const auto& e : fs::directory_iterator(ENCIRCLE_SOURCE_DIR "/idl")) {
    if (e.path().extension() != ".idl") continue;
    std::ifstream in(e.path());
    const std::string text((std::istreambuf_iterator<char>(in)), {});
    n += static_cast<std::size_t>(
        std::distance(std::sregex_iterator(text.begin(), text.end(), def), std::sregex_iterator()));
  }
  return n;
}

TEST(IdlRegistry, ParsesEveryProjectType) {
  EXPECT_GE(structs_in_idl_files(), 38u);  // 38 when this test was written
  EXPECT_EQ(registry().size(), structs_in_idl_files());
  EXPECT_TRUE(registry().find("sensor_msgs::msg::dds_::CompressedImage_"));
  EXPECT_TRUE(registry().find("::encircle::msg::FrameSet"));
  EXPECT_TRUE(registry().find("geometry_msgs::msg::dds_::TwistWithCovariance_"));
}

TEST(IdlRegistry, CompressedImageLayoutMatchesTheIdl) {
  const auto s = registry().at("sensor_msgs::msg::dds_::CompressedImage_");
  ASSERT_EQ(s->fields.size(), 3u);
  EXPECT_EQ(s->fields[0].name, "header");
  EXPECT_EQ(s->fields[0].type.idl_name(), "std_msgs::msg::dds_::Header_");
  EXPECT_EQ(s->fields[1].type.kind, TypeSpec::Kind::kString);
  EXPECT_EQ(s->fields[2].type.idl_name(), "sequence<uint8>");
  EXPECT_EQ(s->location.file, ENCIRCLE_SOURCE_DIR "/idl/sensor_msgs.idl");
}

TEST(IdlRegistry, RelativeNamesResolveInTheEnclosingModule) {
  // geometry_msgs.idl: "Pose_ { Point_ position; ... }" names Point_ of the same module.
  const auto pose = registry().at("geometry_msgs::msg::dds_::Pose_");
  EXPECT_EQ(pose->fields[0].type.struct_type->name, "geometry_msgs::msg::dds_::Point_");
  // nav_msgs.idl reopens module geometry_msgs to add TwistWithCovariance_ { Twist_ twist; }.
  const auto twc = registry().at("geometry_msgs::msg::dds_::TwistWithCovariance_");
  EXPECT_EQ(twc->fields[0].type.struct_type->name, "geometry_msgs::msg::dds_::Twist_");
  EXPECT_EQ(twc->fields[1].type.idl_name(), "double[36]");
}

TEST(IdlRegistry, ConstantsKeepTheirValues) {
  const Constant* c = registry().constant("encircle::msg::TARGET_LOST");
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(std::get<std::uint64_t>(c->value), 2u);
  EXPECT_EQ(c->type.idl_name(), "uint8");
}

TEST(IdlRegistry, MemberCommentsAreKept) {
  const auto h = registry().at("encircle::msg::Header");
  EXPECT_EQ(h->fields[1].comment, "per-writer, +1 per sample from 0: a gap is a loss");
}

TEST(IdlRegistry, SameFilesTwiceAreOneDefinition) {
  const auto r = TypeRegistry::from_paths(
      {ENCIRCLE_SOURCE_DIR "/idl", ENCIRCLE_SOURCE_DIR "/idl/std_msgs.idl"});
  EXPECT_EQ(r.size(), structs_in_idl_files());
}

TEST(IdlRegistry, UnknownTypeSuggestsTheScopedName) {
  try {
    registry().at("CompressedImage");
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean sensor_msgs::msg::dds_::CompressedImage_"),
              std::string::npos)
        << e.what();
  }
}

TEST(IdlRegistry, SchemaIdlIsSelfContainedForEveryType) {
  for (const auto& name : registry().type_names()) {
    const std::string text = registry().schema_idl(name);
    EXPECT_EQ(text.find("#include"), std::string::npos) << name;
    const TypeRegistry r = TypeRegistry::from_text(text, "<schema>");
    ASSERT_TRUE(r.find(name)) << name;
    EXPECT_TRUE(same_structure(*r.at(name), *registry().at(name))) << name;
  }
}

TEST(IdlRegistry, SchemaIdlCarriesCommentsAndConstants) {
  const std::string text = registry().schema_idl("encircle::msg::Header");
  EXPECT_NE(text.find("uint32 seq;  // per-writer, +1 per sample from 0: a gap is a loss"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("const uint8 TARGET_LOST = 2;"), std::string::npos) << text;
  const TypeRegistry r = TypeRegistry::from_text(text);
  EXPECT_EQ(r.at("encircle::msg::Header")->fields[1].comment,
            registry().at("encircle::msg::Header")->fields[1].comment);
}

TEST(IdlRegistry, MultipleDeclaratorsAndConstantSizedArrays) {
  const auto r = TypeRegistry::from_text(
      "module m { const uint32 N = 3; @final struct P { double x, y, z; int16 grid[N][2]; octet o; "
      "char c; "
      "unsigned long long u; long long l; unsigned short us; short s; long i; unsigned long ui; }; "
      "};");
  const auto p = r.at("m::P");
  ASSERT_EQ(p->fields.size(), 12u);
  EXPECT_EQ(p->fields[1].name, "y");
  EXPECT_EQ(p->fields[3].type.idl_name(), "int16[2][3]");  // array of 3 arrays of 2: grid[N][2]
  EXPECT_EQ(p->fields[3].type.array_length, 3u);
  EXPECT_EQ(p->fields[6].type.primitive, Primitive::kUInt64);
  EXPECT_EQ(p->fields[7].type.primitive, Primitive::kInt64);
  EXPECT_EQ(p->fields[8].type.primitive, Primitive::kUInt16);
  EXPECT_EQ(p->fields[9].type.primitive, Primitive::kInt16);
  EXPECT_EQ(p->fields[10].type.primitive, Primitive::kInt32);
  EXPECT_EQ(p->fields[11].type.primitive, Primitive::kUInt32);
}

TEST(IdlRegistry, IncludesResolveBetweenInMemorySources) {
  const auto r = TypeRegistry::from_sources(
      {IdlSource{"b.idl", "#include \"a.idl\"\nmodule b { @final struct B { a::A inner; }; };\n"},
       IdlSource{
           "a.idl",
           "#ifndef A_IDL\n#define A_IDL\nmodule a { @final struct A { int32 v; }; };\n#endif\n"}});
  EXPECT_EQ(r.size(), 2u);
  EXPECT_EQ(r.at("b::B")->fields[0].type.struct_type->name, "a::A");
}

TEST(IdlRegistry, IncludeGuardsSkipTheGuardedText) {
  const auto r = TypeRegistry::from_text(
      "#define SEEN\n#ifndef SEEN\nthis is not IDL\n#else\nmodule m { @final struct S { boolean b; "
      "}; };\n#endif\n");
  EXPECT_TRUE(r.find("m::S"));
}

// ---- error corpus: each case is (IDL text, "line:column", words the message must contain) -----

struct BadIdl {
  const char* name;
  const char* text;
  const char* where;
  const char* says;
};

class IdlErrors : public ::testing::TestWithParam<BadIdl> {};

TEST_P(IdlErrors, NameFileLineAndColumn) {
  const BadIdl& c = GetParam();
  try {
    TypeRegistry::from_text(c.text, "bad.idl");
    FAIL() << c.name << " parsed without error";
  } catch (const IdlError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(std::string("bad.idl:") + c.where + ": ", 0), 0u)
        << c.name << ": " << what;
    EXPECT_NE(what.find(c.says), std::string::npos) << c.name << ": " << what;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Corpus, IdlErrors,
    ::testing::Values(
        BadIdl{"unknown_type", "module m {\n  @final struct S {\n    int33 x;\n  };\n};\n", "3:5",
               "unknown type 'int33'"},
        BadIdl{"missing_semicolon", "module m {\n  @final struct S {\n    int32 x\n  };\n};\n",
               "3:12", "expected ';' after member 'x'"},
        BadIdl{"unknown_annotation", "module m {\n  @topic struct S { int32 x; };\n};\n", "2:4",
               "unknown annotation @topic"},
        BadIdl{"appendable", "module m { @appendable struct S { int32 x; }; };", "1:13",
               "@appendable is not supported"},
        BadIdl{"no_final", "module m {\n  struct S { int32 x; };\n};\n", "2:3",
               "has no @final annotation"},
        BadIdl{"member_annotation", "module m { @final struct S { @key int32 x; }; };", "1:31",
               "annotation @key on a member"},
        BadIdl{"typedef", "module m {\n typedef long T;\n};\n", "2:2",
               "'typedef' is not supported"},
        BadIdl{"enum", "enum E { A, B };", "1:1", "'enum' is not supported"},
        BadIdl{"union_member", "module m { @final struct S { union u; }; };", "1:30",
               "'union' is not supported"},
        BadIdl{"bounded_string", "module m { @final struct S { string<8> s; }; };", "1:36",
               "bounded strings"},
        BadIdl{"bounded_sequence", "module m { @final struct S { sequence<long, 4> s; }; };",
               "1:43", "bounded sequences"},
        BadIdl{"undefined_later",
               "module m {\n @final struct A { B b; };\n @final struct B { long x; };\n};", "2:20",
               "must be defined before it is used"},
        BadIdl{"self_reference", "module m { @final struct A { A next; }; };", "1:30",
               "unknown type 'A'"},
        BadIdl{"duplicate_member", "module m { @final struct S { long x; double x; }; };", "1:45",
               "duplicate member 'x'"},
        BadIdl{"redefinition",
               "module m { @final struct S { long x; }; @final struct S { double x; }; };", "1:48",
               "redefined differently"},
        BadIdl{"zero_array", "module m { @final struct S { long x[0]; }; };", "1:37",
               "must be in [1, 4294967295]"},
        BadIdl{"unknown_array_size", "module m { @final struct S { long x[N]; }; };", "1:37",
               "not a known integer constant"},
        BadIdl{"const_range", "module m { const uint8 C = 300; };", "1:28",
               "out of range for uint8"},
        BadIdl{"const_negative_unsigned", "module m { const uint32 C = -1; };", "1:29",
               "negative value"},
        BadIdl{"unterminated_comment", "module m {\n /* never closed\n};", "2:2",
               "unterminated /* comment"},
        BadIdl{"unterminated_string", "module m { const string S = \"abc\n; };", "1:29",
               "unterminated string"},
        BadIdl{"unclosed_module", "module m {\n @final struct S { long x; };\n", "1:1",
               "module 'm' is not closed"},
        BadIdl{"unclosed_struct", "module m { @final struct S { long x;", "1:19",
               "struct 'S' is not closed"},
        BadIdl{"empty_struct", "module m { @final struct S { }; };", "1:19", "has no members"},
        BadIdl{"missing_module_semicolon", "module m { @final struct S { long x; }; }\n", "1:42",
               "expected ';'"},
        BadIdl{"unsupported_directive", "#pragma keylist S x\n", "1:1",
               "unsupported preprocessor directive '#pragma'"},
        BadIdl{"define_value", "#define N 3\n", "1:1", "#define with a value is not supported"},
        BadIdl{"unterminated_ifndef", "#ifndef X\nmodule m { @final struct S { long x; }; };\n",
               "1:1", "unterminated #ifndef"},
        BadIdl{"include_without_dirs", "#include \"other.idl\"\n", "1:1",
               "cannot find included file 'other.idl'"},
        BadIdl{"keyword_as_name", "module m { @final struct S { long string; }; };", "1:35",
               "is a keyword"},
        BadIdl{"long_double", "module m { @final struct S { long double x; }; };", "1:30",
               "'long double' is not supported"},
        BadIdl{"wstring", "module m { @final struct S { wstring w; }; };", "1:30",
               "type 'wstring' is not supported"},
        BadIdl{"forward_declaration", "module m { @final struct S; };", "1:19",
               "forward declaration"},
        BadIdl{"constant_as_type", "module m { const long C = 1; @final struct S { C x; }; };",
               "1:48", "is a constant, not a type"},
        BadIdl{"stray_character", "module m { $ };", "1:12", "unexpected character '$'"},
        BadIdl{"garbage_definition", "module m { long x; };", "1:12", "expected a definition"}),
    [](const ::testing::TestParamInfo<BadIdl>& p) { return std::string(p.param.name); });

// ---- nesting bounds (kMaxIdlNesting): deep text is an IdlError, never a stack overflow ---------

std::string nested_modules(int n) {
  std::string s;
  for (int i = 0; i < n; ++i) s += "module m" + std::to_string(i) + " { ";
  s += "@final struct S { long x; }; ";
  for (int i = 0; i < n; ++i) s += "}; ";
  return s;
}

std::string nested_sequence_member(int n) {
  std::string t;
  for (int i = 0; i < n; ++i) t += "sequence<";
  t += "long";
  t.append(static_cast<std::size_t>(n), '>');
  return "module m { @final struct S { " + t + " x; }; };";
}

/// S0 { long x; }, S1 { S0 a; }, ...: struct S<k> nests k + 1 levels.
std::string struct_chain(int n) {
  std::string s = "module m { @final struct S0 { long x; }; ";
  for (int i = 1; i < n; ++i)
    s += "@final struct S" + std::to_string(i) + " { S" + std::to_string(i - 1) + " a; }; ";
  return s + "};";
}

std::string expect_idl_error(const std::string& text) {
  try {
    TypeRegistry::from_text(text, "deep.idl");
  } catch (const IdlError& e) {
    return e.what();
  }
  ADD_FAILURE() << "parsed without error";
  return "";
}

TEST(IdlNesting, ModulesUpToTheLimitParse) {
  EXPECT_TRUE(TypeRegistry::from_text(nested_modules(kMaxIdlNesting)).size() == 1u);
  const std::string e = expect_idl_error(nested_modules(kMaxIdlNesting + 1));
  EXPECT_NE(e.find("nested 33 modules deep; at most 32"), std::string::npos) << e;
  // Far beyond: still an error at the 33rd module, not a crash.
  EXPECT_NE(expect_idl_error(nested_modules(200000)).find("modules deep"), std::string::npos);
}

TEST(IdlNesting, SequencesUpToTheLimitParse) {
  const auto r = TypeRegistry::from_text(nested_sequence_member(kMaxIdlNesting - 1));
  EXPECT_EQ(r.at("m::S")->fields[0].type.kind, TypeSpec::Kind::kSequence);
  // 32 sequence levels inside the struct make the member 33 levels deep.
  const std::string member = expect_idl_error(nested_sequence_member(kMaxIdlNesting));
  EXPECT_NE(member.find("member 'x' of struct 'm::S' nests 33 levels"), std::string::npos)
      << member;
  const std::string e = expect_idl_error(nested_sequence_member(kMaxIdlNesting + 1));
  EXPECT_NE(e.find("sequence nested 33 deep"), std::string::npos) << e;
  EXPECT_EQ(e.rfind("deep.idl:1:", 0), 0u) << e;
  EXPECT_NE(expect_idl_error(nested_sequence_member(200000)).find("sequence nested"),
            std::string::npos);
}

TEST(IdlNesting, StructChainsUpToTheLimitParse) {
  const auto r = TypeRegistry::from_text(struct_chain(kMaxIdlNesting));
  EXPECT_TRUE(r.find("m::S31"));
  const std::string e = expect_idl_error(struct_chain(kMaxIdlNesting + 1));
  EXPECT_NE(e.find("member 'a' of struct 'm::S32' nests 33 levels"), std::string::npos) << e;
}

TEST(IdlNesting, ArrayDimensionsAreBounded) {
  std::string dims;
  for (int i = 0; i < 100000; ++i) dims += "[1]";
  const std::string e = expect_idl_error("module m { @final struct S { long x" + dims + "; }; };");
  EXPECT_NE(e.find("more than 32 array dimensions"), std::string::npos) << e;
}

TEST(IdlNesting, IncludeDepthIsBounded) {
  std::vector<IdlSource> src;
  for (int i = 0; i < 40; ++i) {
    src.push_back({"f" + std::to_string(i) + ".idl", "#include \"f" + std::to_string(i + 1) +
                                                         ".idl\"\nmodule m" + std::to_string(i) +
                                                         " { @final struct S { long x; }; };\n"});
  }
  src.push_back({"f40.idl", "module last { @final struct S { long x; }; };\n"});
  try {
    TypeRegistry::from_sources(src);
    FAIL() << "40 nested includes parsed";
  } catch (const IdlError& e) {
    EXPECT_NE(std::string(e.what()).find("included 33 files deep"), std::string::npos) << e.what();
  }
  src.erase(src.begin(), src.begin() + 20);  // f20 .. f40: 21 levels
  EXPECT_EQ(TypeRegistry::from_sources(src).size(), 21u);
}

TEST(IdlRegistry, ErrorsInIncludedFilesNameThatFile) {
  const fs::path dir = fs::temp_directory_path() / "encircle_idl_include_test";
  fs::create_directories(dir);
  {
    std::ofstream(dir / "inner.idl")
        << "module inner {\n  @final struct I {\n    flaot x;\n  };\n};\n";
    std::ofstream(dir / "outer.idl")
        << "#include \"inner.idl\"\nmodule outer { @final struct O { inner::I i; }; };\n";
  }
  try {
    TypeRegistry::from_paths({dir / "outer.idl"});
    FAIL();
  } catch (const IdlError& e) {
    EXPECT_EQ(e.where().file, (dir / "inner.idl").string());
    EXPECT_EQ(e.where().line, 3);
    EXPECT_NE(e.message().find("unknown type 'flaot'"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(IdlRegistry, DefaultPathsFollowTheEnvironment) {
  const fs::path dir = fs::temp_directory_path() / "encircle_idl_env_test";
  fs::create_directories(dir);
  ::setenv("ENCIRCLE_IDL_PATH", dir.c_str(), 1);
  EXPECT_EQ(TypeRegistry::default_paths(), std::vector<fs::path>{dir});
  ::setenv("ENCIRCLE_IDL_PATH", "/nonexistent/idl", 1);
  EXPECT_THROW(TypeRegistry::default_paths(), InvalidArgument);
  ::unsetenv("ENCIRCLE_IDL_PATH");
  // Without the variable a developer build finds its source tree.
  EXPECT_EQ(TypeRegistry::default_paths(),
            std::vector<fs::path>{fs::path(ENCIRCLE_SOURCE_DIR "/idl")});
  EXPECT_EQ(TypeRegistry::from_paths(TypeRegistry::default_paths()).size(), structs_in_idl_files());
  fs::remove_all(dir);
}

TEST(IdlRegistry, MissingPathIsAnError) {
  EXPECT_THROW(TypeRegistry::from_paths({"/nonexistent/encircle.idl"}), IdlError);
}

}  // namespace
}  // namespace encircle::introspection
