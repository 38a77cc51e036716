#pragma once
/// @file
/// TypeRegistry: the topic types, parsed at run time from IDL text (the files in idl/, installed
/// to share/encircle/idl, or the schema text embedded in a recording). The parser understands the
/// subset encircle's IDL uses (see docs/bag-format.md): modules, @final structs, constants,
/// primitives, string, sequence<T>, fixed arrays, scoped struct references, #include and include
/// guards, comments. Anything else is an IdlError naming file:line:column: it never guesses.
///
/// Nesting is bounded (kMaxIdlNesting): module in module, sequence in sequence, and the depth of a
/// member's type (each struct, sequence and array level counts one). The CDR and JSON walkers, the
/// structural comparison and the parser itself recurse along these levels, so text from outside
/// (a recording's schema, a fuzzer) must not be able to exhaust the stack. The deepest type in
/// idl/ and the ROS 2 types it mirrors is 4 levels; ROS 2's own messages stay under 10.
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "encircle/introspection/types.hpp"

namespace encircle::introspection {

/// The most levels of nesting an IDL text may use (see the file comment): 32.
inline constexpr int kMaxIdlNesting = 32;
/// Included files deep (a includes b includes c ...), for the same reason.
inline constexpr int kMaxIdlIncludeDepth = 32;

/// A parse or resolution error; what() starts with "file:line:column: ".
class IdlError : public std::runtime_error {
 public:
  IdlError(SourceLocation where, const std::string& message);
  const SourceLocation& where() const { return where_; }
  /// The message without the location prefix.
  const std::string& message() const { return message_; }

 private:
  SourceLocation where_;
  std::string message_;
};

/// One piece of IDL text with the name used in error messages (a path or "<schema X>").
struct IdlSource {
  std::string name;
  std::string text;
};

/// Struct types and constants by fully scoped name. Immutable once built; cheap to copy (shares
/// the type nodes).
class TypeRegistry {
 public:
  TypeRegistry() = default;

  /// Parses IDL files: each path is a file or a directory (all *.idl in it, sorted by name).
  /// `#include "x.idl"` is looked up next to the including file, then in each given directory
  /// (and the directory of each given file). Each file is parsed once.
  static TypeRegistry from_paths(const std::vector<std::filesystem::path>& paths);
  /// Where encircle's IDL files are: the directories of $ENCIRCLE_IDL_PATH (':'-separated) when
  /// set, else this build's source tree idl/ when it exists (developer machines), else the
  /// installed <prefix>/share/encircle/idl. Throws encircle::InvalidArgument if none exists.
  static std::vector<std::filesystem::path> default_paths();
  /// Parses IDL text (e.g. an MCAP omgidl schema). `#include` is resolved in include_dirs; with
  /// none given, an #include is an error.
  static TypeRegistry from_text(std::string_view text, std::string source_name = "<text>",
                                const std::vector<std::filesystem::path>& include_dirs = {});
  /// Parses several in-memory sources; `#include "name"` resolves to the source of that name
  /// (matched by file name) before falling back to include_dirs.
  static TypeRegistry from_sources(const std::vector<IdlSource>& sources,
                                   const std::vector<std::filesystem::path>& include_dirs = {});

  /// The struct with this DDS type name, or nullptr. A leading "::" is accepted.
  std::shared_ptr<const StructType> find(std::string_view type_name) const;
  /// Like find(), but throws encircle::InvalidArgument naming the type and similar known names.
  std::shared_ptr<const StructType> at(std::string_view type_name) const;
  /// Every struct name, sorted.
  std::vector<std::string> type_names() const;
  std::size_t size() const { return structs_.size(); }

  /// The constant with this scoped name, or nullptr.
  const Constant* constant(std::string_view scoped_name) const;
  /// Every constant, in declaration order.
  std::vector<const Constant*> constants() const;

  /// Self-contained OMG IDL for `type_name`: the struct, every struct it uses (dependencies first)
  /// and the constants of the modules involved, no preprocessor lines. This is what a recording
  /// stores as its "omgidl" schema; from_text() of it yields the same structure.
  std::string schema_idl(std::string_view type_name) const;

 private:
  friend class RegistryBuilder;
  std::map<std::string, std::shared_ptr<const StructType>, std::less<>> structs_;
  std::map<std::string, Constant, std::less<>> constants_;
  std::vector<std::string> constant_order_;  // declaration order
};

}  // namespace encircle::introspection
