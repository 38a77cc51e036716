// IDL parser for TypeRegistry (type_registry.hpp); its lexer is idl_lexer.cpp, the registry and
// its builder type_registry.cpp.
// Grammar (a subset of OMG IDL 4.2, the building blocks encircle's idl/ uses):
//   spec        := (include | definition)*
//   definition  := module | annotation* struct | const          each followed by ';'
//   module      := 'module' ident '{' definition* '}'
//   struct      := '@final' 'struct' ident '{' member+ '}'
//   member      := type declarator (',' declarator)* ';'     declarator := ident ('[' size ']')*
//   type        := primitive | 'string' | 'sequence' '<' type '>' | scoped_name
//   const       := 'const' const_type ident '=' ['-'|'+'] literal
// Preprocessor: #include "f" / <f> (top level only), #ifndef, #ifdef, #define, #undef, #else,
// #endif. Anything else is an IdlError with file:line:column.
#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "encircle/core/check.hpp"
#include "encircle/introspection/type_registry.hpp"
#include "idl_lexer.hpp"
#include "registry_builder.hpp"

namespace encircle::introspection {
namespace {

using idl::describe;
using idl::Lexer;
using idl::reserved_words;
using idl::Token;
using idl::unsupported_keywords;

class Parser {
 public:
  Parser(RegistryBuilder& builder, const std::string& name, std::string_view text,
         std::set<std::string>& macros, fs::path dir)
      : b_(builder), lex_(name, text, macros), dir_(std::move(dir)) {
    cur_ = lex_.next();
  }

  void run() {
    definitions(/*nested=*/false);
    if (cur_.kind != Token::Kind::kEof) fail(cur_, "unexpected " + describe(cur_));
  }

 private:
  [[noreturn]] void fail(const Token& at, const std::string& msg) const {
    throw IdlError(at.loc, msg);
  }
  [[noreturn]] void fail_at(const SourceLocation& at, const std::string& msg) const {
    throw IdlError(at, msg);
  }

  Token take() {
    Token t = cur_;
    last_ = t;
    cur_ = lex_.next();
    return t;
  }
  bool is_punct(const char* p) const { return cur_.kind == Token::Kind::kPunct && cur_.text == p; }
  bool is_word(const char* w) const { return cur_.kind == Token::Kind::kIdent && cur_.text == w; }
  Token expect_punct(const char* p, const std::string& context) {
    if (!is_punct(p)) {
      // A missing ';' is reported where it belongs: right after the previous token.
      if (std::string_view(p) == ";" && last_.kind != Token::Kind::kEof) {
        SourceLocation after = last_.loc;
        after.column += static_cast<int>(last_.text.size());
        fail_at(after, "expected ';' " + context + ", found " + describe(cur_));
      }
      fail(cur_, std::string("expected '") + p + "' " + context + ", found " + describe(cur_));
    }
    return take();
  }
  std::string identifier(const std::string& what) {
    if (cur_.kind != Token::Kind::kIdent)
      fail(cur_, "expected " + what + ", found " + describe(cur_));
    if (reserved_words().count(cur_.text)) {
      fail(cur_, "'" + cur_.text + "' is a keyword and cannot be used as " + what);
    }
    std::string s = take().text;
    if (s.size() > 1 && s[0] == '_') s.erase(0, 1);  // IDL escaped identifier
    return s;
  }
  std::string scoped(const std::string& name) const {
    std::string s;
    for (const auto& m : scope_) s += m + "::";
    return s + name;
  }

  void definitions(bool nested) {
    for (;;) {
      if (cur_.kind == Token::Kind::kEof) return;
      if (nested && is_punct("}")) return;
      if (cur_.kind == Token::Kind::kInclude) {
        const Token inc = take();
        if (!scope_.empty())
          fail(inc, "#include inside a module is not supported (put it at file scope)");
        b_.include(inc.text, dir_, inc.loc);
        continue;
      }
      definition();
    }
  }

  void definition() {
    std::vector<Token> annotations;
    while (is_punct("@")) annotations.push_back(annotation());
    if (is_word("module")) {
      if (!annotations.empty())
        fail(annotations.front(), "annotations on a module are not supported");
      const Token kw = take();
      const std::string name = identifier("a module name");
      expect_punct("{", "after 'module " + name + "'");
      if (static_cast<int>(scope_.size()) >= kMaxIdlNesting) {
        fail(kw, "module '" + name + "' is nested " + std::to_string(scope_.size() + 1) +
                     " modules deep; at most " + std::to_string(kMaxIdlNesting) + " are accepted");
      }
      scope_.push_back(name);
      const std::size_t before = module_definitions_;
      definitions(/*nested=*/true);
      if (cur_.kind == Token::Kind::kEof)
        fail_at(kw.loc, "module '" + name + "' is not closed (missing '}')");
      if (module_definitions_ == before) fail_at(kw.loc, "module '" + name + "' is empty");
      take();  // '}'
      scope_.pop_back();
      expect_punct(";", "after the closing '}' of module '" + name + "'");
      ++module_definitions_;
      return;
    }
    if (is_word("struct")) {
      structure(annotations);
      ++module_definitions_;
      return;
    }
    if (is_word("const")) {
      if (!annotations.empty())
        fail(annotations.front(), "annotations on a constant are not supported");
      constant();
      ++module_definitions_;
      return;
    }
    if (cur_.kind == Token::Kind::kIdent && unsupported_keywords().count(cur_.text)) {
      fail(cur_, "'" + cur_.text +
                     "' is not supported by encircle's IDL subset (supported: module, @final "
                     "struct, const)");
    }
    fail(cur_, "expected a definition (module, struct or const), found " + describe(cur_));
  }

  /// '@' name ['(' ... ')']: only @final is accepted; returns the name token.
  Token annotation() {
    take();  // '@'
    if (cur_.kind != Token::Kind::kIdent) fail(cur_, "expected an annotation name after '@'");
    const Token name = take();
    if (is_punct("("))
      fail(cur_, "annotation parameters are not supported (@" + name.text + "(...))");
    if (name.text == "final") return name;
    if (name.text == "appendable" || name.text == "mutable" || name.text == "extensibility") {
      fail(name, "@" + name.text +
                     " is not supported: only @final structs (plain CDR, XCDR1) can be decoded");
    }
    fail(name, "unknown annotation @" + name.text + " (supported: @final)");
  }

  void structure(const std::vector<Token>& annotations) {
    const Token kw = take();  // 'struct'
    const std::string short_name = identifier("a struct name");
    if (is_punct(";"))
      fail(kw, "forward declaration of struct '" + short_name + "' is not supported");
    if (is_punct(":"))
      fail(cur_, "struct inheritance is not supported (struct '" + short_name + "')");
    bool final = false;
    for (const auto& a : annotations) {
      if (a.text == "final") {
        if (final) fail(a, "duplicate @final");
        final = true;
      }
    }
    if (!final) {
      fail(kw, "struct '" + short_name +
                   "' has no @final annotation: encircle decodes only @final structs (the default "
                   "extensibility differs between IDL compilers, so it is never assumed)");
    }
    auto s = std::make_shared<StructType>();
    s->name = scoped(short_name);
    s->location = kw.loc;
    expect_punct("{", "after 'struct " + short_name + "'");
    while (!is_punct("}")) {
      if (cur_.kind == Token::Kind::kEof)
        fail_at(kw.loc, "struct '" + short_name + "' is not closed (missing '}')");
      member(*s);
    }
    if (s->fields.empty()) fail(kw, "struct '" + short_name + "' has no members");
    take();  // '}'
    expect_punct(";", "after the closing '}' of struct '" + short_name + "'");
    b_.add_struct(std::move(s));
  }

  void member(StructType& s) {
    if (is_punct("@")) {
      take();
      const std::string n = cur_.kind == Token::Kind::kIdent ? cur_.text : std::string();
      fail(cur_, n.empty() ? std::string("expected an annotation name after '@'")
                           : "annotation @" + n + " on a member is not supported");
    }
    const Token type_tok = cur_;
    const TypeSpec type = type_spec();
    for (;;) {
      const Token name_tok = cur_;
      std::string name = identifier("a member name");
      TypeSpec t = type;
      std::vector<std::uint32_t> dims;
      while (is_punct("[")) {
        const Token open = take();
        if (dims.size() >= static_cast<std::size_t>(kMaxIdlNesting)) {
          fail(open, "member '" + name + "' has more than " + std::to_string(kMaxIdlNesting) +
                         " array dimensions");
        }
        dims.push_back(array_size(name));
        expect_punct("]", "after the array size of '" + name + "'");
      }
      for (auto it = dims.rbegin(); it != dims.rend(); ++it) {
        TypeSpec a;
        a.kind = TypeSpec::Kind::kArray;
        a.array_length = *it;
        a.element = std::make_shared<const TypeSpec>(t);
        t = a;
      }
      if (const int d = b_.depth(t) + 1; d > kMaxIdlNesting) {
        fail(name_tok, "member '" + name + "' of struct '" + s.name + "' nests " +
                           std::to_string(d) +
                           " levels deep (each struct, sequence and array counts one); at most " +
                           std::to_string(kMaxIdlNesting) + " are accepted");
      }
      if (s.field_index(name) >= 0) {
        fail(name_tok, "duplicate member '" + name + "' in struct '" + s.name + "' (first at " +
                           s.fields[static_cast<std::size_t>(s.field_index(name))].location.str() +
                           ")");
      }
      Field f;
      f.name = std::move(name);
      f.type = std::move(t);
      f.location = name_tok.loc;
      s.fields.push_back(std::move(f));
      if (is_punct(",")) {
        take();
        continue;
      }
      break;
    }
    const Token semi = expect_punct(";", "after member '" + s.fields.back().name + "'");
    const std::string comment = lex_.comment_after(semi.loc.line, semi.loc.column);
    for (auto& f : s.fields) {
      if (f.comment.empty() && f.location.line == semi.loc.line) f.comment = comment;
    }
    (void)type_tok;
  }

  std::uint32_t array_size(const std::string& member) {
    const Token at = cur_;
    std::uint64_t v = 0;
    if (cur_.kind == Token::Kind::kInt) {
      v = take().int_value;
    } else if (cur_.kind == Token::Kind::kIdent || is_punct("::")) {
      const std::string name = scoped_name();
      const Constant* c = resolve_constant(name);
      if (!c)
        fail(at, "array size of '" + member + "': '" + name + "' is not a known integer constant");
      if (const auto* u = std::get_if<std::uint64_t>(&c->value)) {
        v = *u;
      } else if (const auto* i = std::get_if<std::int64_t>(&c->value); i && *i > 0) {
        v = static_cast<std::uint64_t>(*i);
      } else {
        fail(at, "array size of '" + member + "': constant '" + c->name +
                     "' is not a positive integer");
      }
    } else {
      fail(at, "array size of '" + member +
                   "' must be a positive integer literal or constant, found " + describe(cur_));
    }
    if (v == 0 || v > std::numeric_limits<std::uint32_t>::max()) {
      fail(at,
           "array size of '" + member + "' must be in [1, 4294967295], got " + std::to_string(v));
    }
    return static_cast<std::uint32_t>(v);
  }

  std::string scoped_name() {
    std::string s;
    if (is_punct("::")) {
      take();
      s = "::";
    }
    if (cur_.kind != Token::Kind::kIdent) fail(cur_, "expected a name, found " + describe(cur_));
    s += take().text;
    while (is_punct("::")) {
      take();
      if (cur_.kind != Token::Kind::kIdent)
        fail(cur_, "expected a name after '::', found " + describe(cur_));
      s += "::" + take().text;
    }
    return s;
  }

  /// IDL scoping: a relative name is looked up in the current module, then each enclosing one.
  template <class Find>
  auto resolve(const std::string& name, Find find, std::vector<std::string>* tried = nullptr) const
      -> decltype(find(name)) {
    if (name.rfind("::", 0) == 0) {
      if (tried) tried->push_back(name.substr(2));
      return find(name.substr(2));
    }
    for (std::size_t k = scope_.size() + 1; k-- > 0;) {
      std::string cand;
      for (std::size_t i = 0; i < k; ++i) cand += scope_[i] + "::";
      cand += name;
      if (tried) tried->push_back(cand);
      if (auto r = find(cand)) return r;
    }
    return {};
  }
  const Constant* resolve_constant(const std::string& name) const {
    return resolve(name, [&](const std::string& n) { return b_.find_constant(n); });
  }

  TypeSpec primitive(Primitive p) {
    TypeSpec t;
    t.kind = TypeSpec::Kind::kPrimitive;
    t.primitive = p;
    return t;
  }

  /// A primitive type keyword sequence, or nullopt if the current token does not start one.
  std::optional<Primitive> primitive_keyword() {
    static const std::map<std::string, Primitive, std::less<>> kSimple = {
        {"boolean", Primitive::kBool},  {"octet", Primitive::kOctet},
        {"char", Primitive::kChar},     {"int8", Primitive::kInt8},
        {"uint8", Primitive::kUInt8},   {"int16", Primitive::kInt16},
        {"uint16", Primitive::kUInt16}, {"int32", Primitive::kInt32},
        {"uint32", Primitive::kUInt32}, {"int64", Primitive::kInt64},
        {"uint64", Primitive::kUInt64}, {"short", Primitive::kInt16},
        {"float", Primitive::kFloat32}, {"double", Primitive::kFloat64}};
    if (cur_.kind != Token::Kind::kIdent) return std::nullopt;
    if (auto it = kSimple.find(cur_.text); it != kSimple.end()) {
      take();
      return it->second;
    }
    if (is_word("long")) {
      const Token l = take();
      if (is_word("long")) {
        take();
        return Primitive::kInt64;
      }
      if (is_word("double")) fail(l, "'long double' is not supported");
      return Primitive::kInt32;
    }
    if (is_word("unsigned")) {
      const Token u = take();
      if (is_word("short")) {
        take();
        return Primitive::kUInt16;
      }
      if (is_word("long")) {
        take();
        if (is_word("long")) {
          take();
          return Primitive::kUInt64;
        }
        return Primitive::kUInt32;
      }
      fail(u, "'unsigned' must be followed by 'short' or 'long'");
    }
    return std::nullopt;
  }

  TypeSpec type_spec() {
    const Token at = cur_;
    if (auto p = primitive_keyword()) return primitive(*p);
    if (is_word("string")) {
      take();
      if (is_punct("<")) fail(cur_, "bounded strings (string<N>) are not supported");
      TypeSpec t;
      t.kind = TypeSpec::Kind::kString;
      return t;
    }
    if (is_word("sequence")) {
      const Token kw = take();
      expect_punct("<", "after 'sequence'");
      if (sequence_depth_ >= kMaxIdlNesting) {
        fail(kw, "sequence nested " + std::to_string(sequence_depth_ + 1) + " deep; at most " +
                     std::to_string(kMaxIdlNesting) + " levels are accepted");
      }
      ++sequence_depth_;
      TypeSpec elem = type_spec();
      --sequence_depth_;
      if (is_punct(",")) fail(cur_, "bounded sequences (sequence<T, N>) are not supported");
      expect_punct(">", "to close 'sequence<'");
      TypeSpec t;
      t.kind = TypeSpec::Kind::kSequence;
      t.element = std::make_shared<const TypeSpec>(std::move(elem));
      return t;
    }
    if (cur_.kind == Token::Kind::kIdent && unsupported_keywords().count(cur_.text)) {
      fail(cur_, "type '" + cur_.text + "' is not supported by encircle's IDL subset");
    }
    if (cur_.kind == Token::Kind::kIdent && reserved_words().count(cur_.text)) {
      fail(cur_, "expected a type, found keyword '" + cur_.text + "'");
    }
    if (cur_.kind != Token::Kind::kIdent && !is_punct("::"))
      fail(cur_, "expected a type, found " + describe(cur_));
    const std::string name = scoped_name();
    std::vector<std::string> tried;
    auto s = resolve(
        name, [&](const std::string& n) { return b_.find_struct(n); }, &tried);
    if (!s) {
      if (const Constant* c = resolve_constant(name))
        fail(at, "'" + c->name + "' is a constant, not a type");
      std::string list;
      for (const auto& t : tried) list += (list.empty() ? "" : ", ") + t;
      fail(at, "unknown type '" + name + "' (looked for " + list +
                   "; a struct must be defined before it is used)");
    }
    TypeSpec t;
    t.kind = TypeSpec::Kind::kStruct;
    t.struct_type = std::move(s);
    return t;
  }

  void constant() {
    const Token kw = take();  // 'const'
    const Token type_at = cur_;
    TypeSpec type;
    if (auto p = primitive_keyword()) {
      type = primitive(*p);
    } else if (is_word("string")) {
      take();
      type.kind = TypeSpec::Kind::kString;
    } else {
      fail(type_at, "constant type must be a primitive or string, found " + describe(cur_));
    }
    const Token name_tok = cur_;
    const std::string name = identifier("a constant name");
    expect_punct("=", "after constant name '" + name + "'");
    Constant c;
    c.name = scoped(name);
    c.type = type;
    c.location = name_tok.loc;
    bool negative = false;
    const Token value_at = cur_;
    if (is_punct("-") || is_punct("+")) negative = take().text == "-";
    auto bad = [&](const std::string& why) { fail(value_at, "constant '" + name + "': " + why); };
    if (type.kind == TypeSpec::Kind::kString) {
      if (cur_.kind != Token::Kind::kString || negative) bad("expected a string literal");
      c.value = take().text;
    } else if (type.primitive == Primitive::kBool) {
      if (negative || !(is_word("TRUE") || is_word("FALSE"))) bad("expected TRUE or FALSE");
      c.value = take().text == "TRUE";
    } else if (type.primitive == Primitive::kChar) {
      if (cur_.kind != Token::Kind::kChar || negative) bad("expected a character literal");
      c.value = take().text;
    } else if (type.primitive == Primitive::kFloat32 || type.primitive == Primitive::kFloat64) {
      if (cur_.kind != Token::Kind::kFloat && cur_.kind != Token::Kind::kInt)
        bad("expected a number");
      const Token v = take();
      double d = v.kind == Token::Kind::kFloat ? v.float_value : static_cast<double>(v.int_value);
      c.value = negative ? -d : d;
    } else {
      if (cur_.kind != Token::Kind::kInt)
        bad("expected an integer literal, found " + describe(cur_));
      const std::uint64_t mag = take().int_value;
      const Primitive p = type.primitive;
      const bool is_signed = p == Primitive::kInt8 || p == Primitive::kInt16 ||
                             p == Primitive::kInt32 || p == Primitive::kInt64;
      const unsigned bits = static_cast<unsigned>(primitive_size(p) * 8);
      if (is_signed) {
        const std::uint64_t max_pos = (std::uint64_t{1} << (bits - 1)) - 1;
        if (mag > max_pos + (negative ? 1 : 0))
          bad("value out of range for " + std::string(primitive_name(p)));
        c.value = negative ? static_cast<std::int64_t>(0 - mag) : static_cast<std::int64_t>(mag);
      } else {
        const std::uint64_t max =
            bits == 64 ? std::numeric_limits<std::uint64_t>::max() : (std::uint64_t{1} << bits) - 1;
        if (negative && mag != 0)
          bad("negative value for unsigned type " + std::string(primitive_name(p)));
        if (mag > max)
          bad("value " + std::to_string(mag) + " out of range for " +
              std::string(primitive_name(p)));
        c.value = mag;
      }
    }
    expect_punct(";", "after constant '" + name + "'");
    (void)kw;
    b_.add_constant(std::move(c));
  }

  RegistryBuilder& b_;
  Lexer lex_;
  fs::path dir_;
  Token cur_;
  Token last_;
  std::vector<std::string> scope_;
  int sequence_depth_ = 0;  // sequence<...> being parsed, one inside the other
  std::size_t module_definitions_ = 0;
};

}  // namespace

void RegistryBuilder::parse(const std::string& name, std::string_view text, const fs::path& dir) {
  if (include_depth_ >= kMaxIdlIncludeDepth) {
    throw IdlError(SourceLocation{name, 0, 0},
                   "included " + std::to_string(include_depth_ + 1) + " files deep; at most " +
                       std::to_string(kMaxIdlIncludeDepth) + " are accepted");
  }
  ++include_depth_;
  struct Leave {
    int& d;
    ~Leave() { --d; }
  } leave{include_depth_};
  Parser p(*this, name, text, macros_, dir);
  p.run();
}

}  // namespace encircle::introspection
