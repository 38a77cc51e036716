#pragma once
// Internal to TypeRegistry: the IDL lexer with the preprocessor subset (#include, #ifndef,
// #ifdef, #define, #undef, #else, #endif), see idl_parser.cpp for the grammar.
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "encircle/introspection/type_registry.hpp"

namespace encircle::introspection::idl {

struct Token {
  enum class Kind { kIdent, kInt, kFloat, kString, kChar, kPunct, kInclude, kEof };
  Kind kind = Kind::kEof;
  std::string text;  // identifier, punctuation, string / char contents, include target, number text
  std::uint64_t int_value = 0;
  double float_value = 0.0;
  SourceLocation loc;
};

/// "end of file", "'{'", "string literal \"x\"": a token as error messages name it.
std::string describe(const Token& t);

/// Tokens of one source, with the preprocessor subset applied.
class Lexer {
 public:
  Lexer(std::string name, std::string_view text, std::set<std::string>& macros)
      : name_(std::move(name)), text_(text), macros_(macros) {}

  Token next();

  /// The `//` comment that starts on `line` after `column`, or "".
  std::string comment_after(int line, int column) const;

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
  void advance();
  bool active() const { return conditions_.empty() || conditions_.back().active; }
  void skip_space();
  Token make(Token::Kind k, std::string text) const;
  void record_comment(const SourceLocation& at, std::string_view body);
  std::string rest_of_line();
  static std::string first_word(const std::string& s, std::string* rest);
  static bool is_identifier(const std::string& s);

  /// Handles one preprocessor line; returns an include token when an active #include was read.
  std::optional<Token> directive();

  Token token();
  Token number(const SourceLocation& at);
  Token quoted(const SourceLocation& at, char quote);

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

/// IDL keywords of constructs this subset does not support (an error names them).
const std::set<std::string, std::less<>>& unsupported_keywords();
/// Words that cannot name a member, type or constant.
const std::set<std::string, std::less<>>& reserved_words();

}  // namespace encircle::introspection::idl
