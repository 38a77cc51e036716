// IDL lexer and preprocessor subset for TypeRegistry (idl_lexer.hpp).
#include "idl_lexer.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace encircle::introspection::idl {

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

Token Lexer::next() {
  for (;;) {
    skip_space();
    if (pos_ >= text_.size()) {
      if (!conditions_.empty()) {
        throw IdlError(conditions_.back().opened, "unterminated #" + conditions_.back().directive +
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

std::string Lexer::comment_after(int line, int column) const {
  auto it = comments_.find(line);
  if (it == comments_.end() || it->second.first <= column) return "";
  return it->second.second;
}

void Lexer::advance() {
  if (text_[pos_] == '\n') {
    ++line_;
    column_ = 1;
    at_line_start_ = true;
  } else {
    ++column_;
  }
  ++pos_;
}

void Lexer::skip_space() {
  while (pos_ < text_.size()) {
    const char c = text_[pos_];
    if (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v') {
      advance();
    } else {
      break;
    }
  }
}

Token Lexer::make(Token::Kind k, std::string text) const {
  Token t;
  t.kind = k;
  t.text = std::move(text);
  t.loc = here();
  return t;
}

void Lexer::record_comment(const SourceLocation& at, std::string_view body) {
  std::string s(body);
  const auto b = s.find_first_not_of(" \t/");
  const auto e = s.find_last_not_of(" \t\r");
  s = (b == std::string::npos) ? std::string() : s.substr(b, e - b + 1);
  comments_.emplace(at.line, std::make_pair(at.column, s));
}

std::string Lexer::rest_of_line() {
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

std::string Lexer::first_word(const std::string& s, std::string* rest) {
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

bool Lexer::is_identifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  return std::all_of(s.begin(), s.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_';
  });
}

std::optional<Token> Lexer::directive() {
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
      throw IdlError(at,
                     "malformed #include (expected #include \"file.idl\" or #include <file.idl>)");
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

Token Lexer::token() {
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

Token Lexer::number(const SourceLocation& at) {
  const std::size_t start = pos_;
  bool is_float = false;
  if (text_[pos_] == '0' && (peek(1) == 'x' || peek(1) == 'X')) {
    advance();
    advance();
    while (pos_ < text_.size() && std::isxdigit(static_cast<unsigned char>(text_[pos_]))) advance();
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

Token Lexer::quoted(const SourceLocation& at, char quote) {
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

}  // namespace encircle::introspection::idl
