// IDL lexer, preprocessor subset and parser for TypeRegistry (type_registry.hpp).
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
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include "encircle/core/check.hpp"
#include "encircle/introspection/type_registry.hpp"

namespace encircle::introspection {

namespace fs = std::filesystem;

IdlError::IdlError(SourceLocation where, const std::string& message)
    : std::runtime_error(where.str() + ": " + message),
      where_(std::move(where)),
      message_(message) {}

namespace {

struct Token {
  enum class Kind { kIdent, kInt, kFloat, kString, kChar, kPunct, kInclude, kEof };
  Kind kind = Kind::kEof;
  std::string text;  // identifier, punctuation, string / char contents, include target, number text
  std::uint64_t int_value = 0;
  double float_value = 0.0;
  SourceLocation loc;
};

std::string describe(const Token& t) {
  switch (t.kind) {
    case Token::Kind::kEof:
      return "end of file";
    case Token::Kind::kString:
      return "string literal \"" + t.text + "\"";
    case Token::Kind::kChar:
      return "character literal";
    case Token::Kind::kInclude:
      return "#include";
    default:
      return "'" + t.text + "'";
  }
}

/// Tokens of one source, with the preprocessor subset applied.
class Lexer {
 public:
  Lexer(std::string name, std::string_view text, std::set<std::string>& macros)
      : name_(std::move(name)), text_(text), macros_(macros) {}

  Token next() {
    for (;;) {
      skip_space();
      if (pos_ >= text_.size()) {
        if (!conditions_.empty()) {
          throw IdlError(conditions_.back().opened, "unterminated #" +
                                                        conditions_.back().directive +
                                                        " (no matching #endif before end of file)");
        }
        return make(Token::Kind::kEof, "");
      }
      const char c = text_[pos_];
      if (c == '/' && peek(1) == '/') {
        const SourceLocation at = here();
        const std::size_t start = pos_ + 2;
        while (pos_ < text_.size() && text_[pos_] != '\n') advance();
        if (active()) record_comment(at, text_.substr(start, pos_ - start));
        continue;
      }
      if (c == '/' && peek(1) == '*') {
        const SourceLocation at = here();
        advance();
        advance();
        for (;;) {
          if (pos_ >= text_.size()) throw IdlError(at, "unterminated /* comment");
          if (text_[pos_] == '*' && peek(1) == '/') {
            advance();
            advance();
            break;
          }
          advance();
        }
        continue;
      }
      if (c == '#' && at_line_start_) {
        if (auto inc = directive()) return *inc;
        continue;
      }
      if (!active()) {
        while (pos_ < text_.size() && text_[pos_] != '\n') advance();
        continue;
      }
      at_line_start_ = false;
      return token();
    }
  }

  /// The `//` comment that starts on `line` after `column`, or "".
  std::string comment_after(int line, int column) const {
    auto it = comments_.find(line);
    if (it == comments_.end() || it->second.first <= column) return "";
    return it->second.second;
  }

  const std::string& name() const { return name_; }

 private:
  struct Condition {
    bool active;
    bool parent_active;
    bool seen_else;
    std::string directive;
    SourceLocation opened;
  };

  SourceLocation here() const { return SourceLocation{name_, line_, column_}; }
  char peek(std::size_t k) const { return pos_ + k < text_.size() ? text_[pos_ + k] : '\0'; }
  void advance() {
    if (text_[pos_] == '\n') {
      ++line_;
      column_ = 1;
      at_line_start_ = true;
    } else {
      ++column_;
    }
    ++pos_;
  }
  bool active() const { return conditions_.empty() || conditions_.back().active; }
  void skip_space() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v') {
        advance();
      } else {
        break;
      }
    }
  }
  Token make(Token::Kind k, std::string text) const {
    Token t;
    t.kind = k;
    t.text = std::move(text);
    t.loc = here();
    return t;
  }
  void record_comment(const SourceLocation& at, std::string_view body) {
    std::string s(body);
    const auto b = s.find_first_not_of(" \t/");
    const auto e = s.find_last_not_of(" \t\r");
    s = (b == std::string::npos) ? std::string() : s.substr(b, e - b + 1);
    comments_.emplace(at.line, std::make_pair(at.column, s));
  }

  std::string rest_of_line() {
    const std::size_t start = pos_;
    while (pos_ < text_.size() && text_[pos_] != '\n') {
      if (text_[pos_] == '/' && (peek(1) == '/' || peek(1) == '*')) break;
      advance();
    }
    std::string s(text_.substr(start, pos_ - start));
    // Drop a trailing comment on the directive line.
    if (pos_ < text_.size() && text_[pos_] == '/' && peek(1) == '/') {
      while (pos_ < text_.size() && text_[pos_] != '\n') advance();
    }
    const auto e = s.find_last_not_of(" \t\r");
    return e == std::string::npos ? std::string() : s.substr(0, e + 1);
  }

  static std::string first_word(const std::string& s, std::string* rest) {
    const auto b = s.find_first_not_of(" \t");
    if (b == std::string::npos) {
      if (rest) rest->clear();
      return "";
    }
    auto e = s.find_first_of(" \t", b);
    if (e == std::string::npos) e = s.size();
    if (rest) {
      const auto r = s.find_first_not_of(" \t", e);
      *rest = r == std::string::npos ? std::string() : s.substr(r);
    }
    return s.substr(b, e - b);
  }

  static bool is_identifier(const std::string& s) {
    if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
    return std::all_of(s.begin(), s.end(), [](char ch) {
      return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_';
    });
  }

  /// Handles one preprocessor line; returns an include token when an active #include was read.
  std::optional<Token> directive() {
    const SourceLocation at = here();
    advance();  // '#'
    std::string rest;
    const std::string line = rest_of_line();
    const std::string word = first_word(line, &rest);
    std::string extra;
    const std::string arg = first_word(rest, &extra);
    if (word == "ifndef" || word == "ifdef") {
      if (!is_identifier(arg) || !extra.empty())
        throw IdlError(at, "#" + word + " needs one macro name");
      const bool defined = macros_.count(arg) > 0;
      const bool cond = word == "ifndef" ? !defined : defined;
      conditions_.push_back(Condition{active() && cond, active(), false, word, at});
      return std::nullopt;
    }
    if (word == "else") {
      if (conditions_.empty() || conditions_.back().seen_else)
        throw IdlError(at, "#else without #ifndef/#ifdef");
      auto& c = conditions_.back();
      c.seen_else = true;
      c.active = c.parent_active && !c.active;
      return std::nullopt;
    }
    if (word == "endif") {
      if (conditions_.empty()) throw IdlError(at, "#endif without #ifndef/#ifdef");
      conditions_.pop_back();
      return std::nullopt;
    }
    if (!active()) return std::nullopt;
    if (word == "define") {
      if (!is_identifier(arg)) throw IdlError(at, "#define needs a macro name");
      if (!extra.empty()) {
        throw IdlError(at,
                       "#define with a value is not supported (only include guards: #define NAME)");
      }
      macros_.insert(arg);
      return std::nullopt;
    }
    if (word == "undef") {
      if (!is_identifier(arg)) throw IdlError(at, "#undef needs a macro name");
      macros_.erase(arg);
      return std::nullopt;
    }
    if (word == "include") {
      const auto b = rest.find_first_not_of(" \t");
      if (b == std::string::npos) throw IdlError(at, "#include needs a file name in \"\" or <>");
      const char open = rest[b];
      const char close = open == '"' ? '"' : (open == '<' ? '>' : '\0');
      const auto e = close ? rest.find(close, b + 1) : std::string::npos;
      if (e == std::string::npos || rest.find_first_not_of(" \t", e + 1) != std::string::npos) {
        throw IdlError(
            at, "malformed #include (expected #include \"file.idl\" or #include <file.idl>)");
      }
      Token t;
      t.kind = Token::Kind::kInclude;
      t.text = rest.substr(b + 1, e - b - 1);
      t.loc = at;
      return t;
    }
    throw IdlError(
        at, "unsupported preprocessor directive '#" + word +
                "' (supported: #include, #ifndef, #ifdef, #define NAME, #undef, #else, #endif)");
  }

  Token token() {
    const SourceLocation at = here();
    const char c = text_[pos_];
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      const std::size_t start = pos_;
      while (pos_ < text_.size() &&
             (std::isalnum(static_cast<unsigned char>(text_[pos_])) || text_[pos_] == '_')) {
        advance();
      }
      Token t;
      t.kind = Token::Kind::kIdent;
      t.text = std::string(text_.substr(start, pos_ - start));
      t.loc = at;
      return t;
    }
    if (std::isdigit(static_cast<unsigned char>(c)) ||
        (c == '.' && std::isdigit(static_cast<unsigned char>(peek(1))))) {
      return number(at);
    }
    if (c == '"' || c == '\'') return quoted(at, c);
    if (c == ':' && peek(1) == ':') {
      advance();
      advance();
      Token t;
      t.kind = Token::Kind::kPunct;
      t.text = "::";
      t.loc = at;
      return t;
    }
    static constexpr std::string_view kPunct = "{}[]<>();,:=@+-*/%&|^~";
    if (kPunct.find(c) != std::string_view::npos) {
      advance();
      Token t;
      t.kind = Token::Kind::kPunct;
      t.text = std::string(1, c);
      t.loc = at;
      return t;
    }
    throw IdlError(at, std::string("unexpected character '") + c + "'");
  }

  Token number(const SourceLocation& at) {
    const std::size_t start = pos_;
    bool is_float = false;
    if (text_[pos_] == '0' && (peek(1) == 'x' || peek(1) == 'X')) {
      advance();
      advance();
      while (pos_ < text_.size() && std::isxdigit(static_cast<unsigned char>(text_[pos_])))
        advance();
    } else {
      while (pos_ < text_.size()) {
        const char ch = text_[pos_];
        if (std::isdigit(static_cast<unsigned char>(ch))) {
          advance();
        } else if (ch == '.') {
          is_float = true;
          advance();
        } else if (ch == 'e' || ch == 'E') {
          is_float = true;
          advance();
          if (pos_ < text_.size() && (text_[pos_] == '+' || text_[pos_] == '-')) advance();
        } else {
          break;
        }
      }
    }
    if (pos_ < text_.size() &&
        (std::isalnum(static_cast<unsigned char>(text_[pos_])) || text_[pos_] == '_')) {
      throw IdlError(at, "malformed number (suffixes and fixed-point literals are not supported)");
    }
    Token t;
    t.loc = at;
    t.text = std::string(text_.substr(start, pos_ - start));
    if (is_float) {
      t.kind = Token::Kind::kFloat;
      const char* b = t.text.data();
      const auto r = std::from_chars(b, b + t.text.size(), t.float_value);
      if (r.ec != std::errc() || r.ptr != b + t.text.size())
        throw IdlError(at, "malformed number '" + t.text + "'");
      return t;
    }
    t.kind = Token::Kind::kInt;
    int base = 10;
    std::size_t skip = 0;
    if (t.text.size() > 2 && (t.text[1] == 'x' || t.text[1] == 'X')) {
      base = 16;
      skip = 2;
    } else if (t.text.size() > 1 && t.text[0] == '0') {
      base = 8;
      skip = 1;
    }
    const char* b = t.text.data() + skip;
    const char* e = t.text.data() + t.text.size();
    const auto r = std::from_chars(b, e, t.int_value, base);
    if (r.ec == std::errc::result_out_of_range)
      throw IdlError(at, "integer literal '" + t.text + "' is too large");
    if (r.ec != std::errc() || r.ptr != e) throw IdlError(at, "malformed integer '" + t.text + "'");
    return t;
  }

  Token quoted(const SourceLocation& at, char quote) {
    advance();
    std::string out;
    for (;;) {
      if (pos_ >= text_.size() || text_[pos_] == '\n') {
        throw IdlError(
            at, quote == '"' ? "unterminated string literal" : "unterminated character literal");
      }
      char ch = text_[pos_];
      if (ch == quote) {
        advance();
        break;
      }
      if (ch == '\\') {
        advance();
        if (pos_ >= text_.size()) throw IdlError(at, "unterminated escape");
        const char e = text_[pos_];
        advance();
        switch (e) {
          case 'n':
            out += '\n';
            break;
          case 't':
            out += '\t';
            break;
          case 'r':
            out += '\r';
            break;
          case '0':
            out += '\0';
            break;
          case '\\':
            out += '\\';
            break;
          case '"':
            out += '"';
            break;
          case '\'':
            out += '\'';
            break;
          case 'x': {
            int v = 0;
            int n = 0;
            while (n < 2 && pos_ < text_.size() &&
                   std::isxdigit(static_cast<unsigned char>(text_[pos_]))) {
              const char h = text_[pos_];
              v = v * 16 + (std::isdigit(static_cast<unsigned char>(h))
                                ? h - '0'
                                : (std::tolower(h) - 'a' + 10));
              advance();
              ++n;
            }
            if (n == 0) throw IdlError(at, "\\x escape needs hex digits");
            out += static_cast<char>(v);
            break;
          }
          default:
            throw IdlError(at, std::string("unsupported escape '\\") + e + "'");
        }
        continue;
      }
      out += ch;
      advance();
    }
    Token t;
    t.kind = quote == '"' ? Token::Kind::kString : Token::Kind::kChar;
    t.text = std::move(out);
    t.loc = at;
    if (t.kind == Token::Kind::kChar && t.text.size() != 1)
      throw IdlError(at, "character literal must hold one character");
    return t;
  }

  std::string name_;
  std::string_view text_;
  std::set<std::string>& macros_;
  std::size_t pos_ = 0;
  int line_ = 1;
  int column_ = 1;
  bool at_line_start_ = true;
  std::vector<Condition> conditions_;
  std::map<int, std::pair<int, std::string>> comments_;
};

const std::set<std::string, std::less<>>& unsupported_keywords() {
  static const std::set<std::string, std::less<>> k = {
      "typedef", "union",    "enum",       "interface", "exception", "valuetype", "native",
      "bitmask", "bitset",   "typeprefix", "typeid",    "abstract",  "local",     "component",
      "home",    "porttype", "connector",  "eventtype", "map",       "any",       "fixed",
      "wchar",   "wstring",  "Object",     "ValueBase", "import"};
  return k;
}

const std::set<std::string, std::less<>>& reserved_words() {
  static const std::set<std::string, std::less<>> k = {
      "module", "struct", "const",    "sequence", "string", "boolean", "octet", "char",
      "short",  "long",   "unsigned", "float",    "double", "int8",    "uint8", "int16",
      "uint16", "int32",  "uint32",   "int64",    "uint64", "TRUE",    "FALSE"};
  return k;
}

}  // namespace

/// Builds a TypeRegistry from files and in-memory sources; one Parser per source.
class RegistryBuilder {
 public:
  explicit RegistryBuilder(std::vector<fs::path> include_dirs)
      : include_dirs_(std::move(include_dirs)) {}

  void add_memory_source(const IdlSource& s) { memory_.push_back(s); }

  void parse_file(const fs::path& path) {
    std::error_code ec;
    fs::path canon = fs::weakly_canonical(path, ec);
    if (ec) canon = path;
    const std::string key = "file:" + canon.string();
    if (done_.count(key)) return;
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IdlError(SourceLocation{path.string(), 0, 0}, "cannot open IDL file");
    std::ostringstream ss;
    ss << in.rdbuf();
    done_.insert(key);
    parse(path.string(), ss.str(), path.parent_path());
  }

  void parse_memory(std::size_t index) {
    const std::string key = "mem:" + std::to_string(index);
    if (done_.count(key)) return;
    done_.insert(key);
    parse(memory_[index].name, memory_[index].text, fs::path());
  }

  void include(const std::string& target, const fs::path& from_dir, const SourceLocation& at) {
    for (std::size_t i = 0; i < memory_.size(); ++i) {
      if (fs::path(memory_[i].name).filename() == fs::path(target).filename() ||
          memory_[i].name == target) {
        parse_memory(i);
        return;
      }
    }
    std::vector<fs::path> tried;
    auto try_dir = [&](const fs::path& dir) {
      const fs::path p = dir / target;
      tried.push_back(p);
      std::error_code ec;
      if (fs::is_regular_file(p, ec)) {
        parse_file(p);
        return true;
      }
      return false;
    };
    if (!from_dir.empty() && try_dir(from_dir)) return;
    for (const auto& d : include_dirs_) {
      if (try_dir(d)) return;
    }
    std::string where;
    for (const auto& p : tried) where += (where.empty() ? "" : ", ") + p.string();
    throw IdlError(at, "cannot find included file '" + target + "'" +
                           (where.empty() ? std::string(" (no include directories given)")
                                          : " (looked for " + where + ")"));
  }

  void add_struct(std::shared_ptr<StructType> s) {
    if (auto c = reg_.constants_.find(s->name); c != reg_.constants_.end()) {
      throw IdlError(s->location, "'" + s->name + "' is already defined as a constant at " +
                                      c->second.location.str());
    }
    auto it = reg_.structs_.find(s->name);
    if (it != reg_.structs_.end()) {
      if (same_structure(*it->second, *s))
        return;  // the same file seen twice (e.g. installed + source)
      throw IdlError(s->location, "struct '" + s->name +
                                      "' redefined differently (first defined at " +
                                      it->second->location.str() + ")");
    }
    reg_.structs_.emplace(s->name, std::move(s));
  }

  void add_constant(Constant c) {
    if (auto s = reg_.structs_.find(c.name); s != reg_.structs_.end()) {
      throw IdlError(c.location, "'" + c.name + "' is already defined as a struct at " +
                                     s->second->location.str());
    }
    auto it = reg_.constants_.find(c.name);
    if (it != reg_.constants_.end()) {
      if (it->second.value == c.value && same_structure(it->second.type, c.type)) return;
      throw IdlError(c.location, "constant '" + c.name +
                                     "' redefined differently (first defined at " +
                                     it->second.location.str() + ")");
    }
    reg_.constant_order_.push_back(c.name);
    reg_.constants_.emplace(c.name, std::move(c));
  }

  std::shared_ptr<const StructType> find_struct(const std::string& name) const {
    auto it = reg_.structs_.find(name);
    return it == reg_.structs_.end() ? nullptr : it->second;
  }
  const Constant* find_constant(const std::string& name) const {
    auto it = reg_.constants_.find(name);
    return it == reg_.constants_.end() ? nullptr : &it->second;
  }

  TypeRegistry take() { return std::move(reg_); }

 private:
  void parse(const std::string& name, std::string_view text, const fs::path& dir);

  std::vector<fs::path> include_dirs_;
  std::vector<IdlSource> memory_;
  std::set<std::string> done_;
  std::set<std::string> macros_;
  TypeRegistry reg_;
};

namespace {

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
        take();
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
      take();
      expect_punct("<", "after 'sequence'");
      TypeSpec elem = type_spec();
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
  std::size_t module_definitions_ = 0;
};

}  // namespace

void RegistryBuilder::parse(const std::string& name, std::string_view text, const fs::path& dir) {
  Parser p(*this, name, text, macros_, dir);
  p.run();
}

TypeRegistry TypeRegistry::from_paths(const std::vector<fs::path>& paths) {
  std::vector<fs::path> files;
  std::vector<fs::path> dirs;
  for (const auto& p : paths) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      dirs.push_back(p);
      std::vector<fs::path> found;
      for (const auto& e : fs::directory_iterator(p)) {
        if (e.is_regular_file() && e.path().extension() == ".idl") found.push_back(e.path());
      }
      std::sort(found.begin(), found.end());
      files.insert(files.end(), found.begin(), found.end());
    } else if (fs::is_regular_file(p, ec)) {
      files.push_back(p);
      dirs.push_back(p.parent_path());
    } else {
      throw IdlError(SourceLocation{p.string(), 0, 0}, "no such IDL file or directory");
    }
  }
  RegistryBuilder b(dirs);
  for (const auto& f : files) b.parse_file(f);
  return b.take();
}

std::vector<fs::path> TypeRegistry::default_paths() {
  std::error_code ec;
  if (const char* env = std::getenv("ENCIRCLE_IDL_PATH"); env && *env) {
    std::vector<fs::path> out;
    std::string_view rest(env);
    while (!rest.empty()) {
      const auto colon = rest.find(':');
      const std::string_view part = rest.substr(0, colon);
      if (!part.empty()) {
        if (!fs::is_directory(fs::path(part), ec)) {
          throw InvalidArgument("ENCIRCLE_IDL_PATH: '" + std::string(part) +
                                "' is not a directory");
        }
        out.emplace_back(part);
      }
      rest = colon == std::string_view::npos ? std::string_view() : rest.substr(colon + 1);
    }
    if (!out.empty()) return out;
  }
  for (const char* dir : {ENCIRCLE_IDL_SOURCE_DIR, ENCIRCLE_IDL_INSTALL_DIR}) {
    if (fs::is_directory(dir, ec)) return {fs::path(dir)};
  }
  throw InvalidArgument(std::string("no IDL directory: set ENCIRCLE_IDL_PATH (looked for ") +
                        ENCIRCLE_IDL_SOURCE_DIR + " and " + ENCIRCLE_IDL_INSTALL_DIR + ")");
}

TypeRegistry TypeRegistry::from_text(std::string_view text, std::string source_name,
                                     const std::vector<fs::path>& include_dirs) {
  return from_sources({IdlSource{std::move(source_name), std::string(text)}}, include_dirs);
}

TypeRegistry TypeRegistry::from_sources(const std::vector<IdlSource>& sources,
                                        const std::vector<fs::path>& include_dirs) {
  RegistryBuilder b(include_dirs);
  for (const auto& s : sources) b.add_memory_source(s);
  for (std::size_t i = 0; i < sources.size(); ++i) b.parse_memory(i);
  return b.take();
}

std::shared_ptr<const StructType> TypeRegistry::find(std::string_view type_name) const {
  if (type_name.rfind("::", 0) == 0) type_name.remove_prefix(2);
  auto it = structs_.find(type_name);
  return it == structs_.end() ? nullptr : it->second;
}

std::shared_ptr<const StructType> TypeRegistry::at(std::string_view type_name) const {
  if (auto s = find(type_name)) return s;
  // Suggest types with the same short name (the usual mistake is the module path).
  std::string_view short_name = type_name;
  if (auto pos = short_name.rfind("::"); pos != std::string_view::npos)
    short_name.remove_prefix(pos + 2);
  std::string similar;
  for (const auto& [name, s] : structs_) {
    if (s->short_name() == short_name || s->short_name() == std::string(short_name) + "_") {
      similar += (similar.empty() ? "" : ", ") + name;
    }
  }
  throw InvalidArgument("type registry: unknown type '" + std::string(type_name) + "' (" +
                        std::to_string(structs_.size()) + " types known" +
                        (similar.empty() ? std::string() : "; did you mean " + similar + "?") +
                        ")");
}

std::vector<std::string> TypeRegistry::type_names() const {
  std::vector<std::string> out;
  out.reserve(structs_.size());
  for (const auto& kv : structs_) out.push_back(kv.first);
  return out;
}

const Constant* TypeRegistry::constant(std::string_view scoped_name) const {
  if (scoped_name.rfind("::", 0) == 0) scoped_name.remove_prefix(2);
  auto it = constants_.find(scoped_name);
  return it == constants_.end() ? nullptr : &it->second;
}

std::vector<const Constant*> TypeRegistry::constants() const {
  std::vector<const Constant*> out;
  for (const auto& name : constant_order_) out.push_back(&constants_.find(name)->second);
  return out;
}

}  // namespace encircle::introspection
