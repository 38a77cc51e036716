#pragma once
// Internal to TypeRegistry: collects the structs and constants of every source (files found
// through the include directories, or in-memory sources), one Parser (idl_parser.cpp) per source.
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "encircle/introspection/type_registry.hpp"

namespace encircle::introspection {

namespace fs = std::filesystem;

/// Builds a TypeRegistry from files and in-memory sources; one Parser per source.
class RegistryBuilder {
 public:
  explicit RegistryBuilder(std::vector<fs::path> include_dirs)
      : include_dirs_(std::move(include_dirs)) {}

  /// An in-memory source that includes can name (by file name) before the include directories.
  void add_memory_source(const IdlSource& s) { memory_.push_back(s); }
  /// Parses a file once (by canonical path); throws IdlError when it cannot be read.
  void parse_file(const fs::path& path);
  /// Parses the index-th in-memory source once.
  void parse_memory(std::size_t index);
  /// Resolves an #include: in-memory sources, the including file's folder, the include
  /// directories; throws IdlError naming every place looked at.
  void include(const std::string& target, const fs::path& from_dir, const SourceLocation& at);
  /// Adds a struct; the same struct seen twice is fine, a different one of that name is an error.
  void add_struct(std::shared_ptr<StructType> s);
  /// Adds a constant; the same rules as add_struct.
  void add_constant(Constant c);
  std::shared_ptr<const StructType> find_struct(const std::string& name) const;
  /// Levels of nesting of a type (0 for a primitive or string; a struct, sequence or array is one
  /// more than its deepest member / element). Structs are looked up in the depths recorded by
  /// add_struct, so this never recurses further than the type's own sequence/array levels.
  int depth(const TypeSpec& t) const;
  const Constant* find_constant(const std::string& name) const;

  TypeRegistry take() { return std::move(reg_); }

 private:
  void parse(const std::string& name, std::string_view text, const fs::path& dir);

  std::vector<fs::path> include_dirs_;
  std::vector<IdlSource> memory_;
  std::set<std::string> done_;
  std::set<std::string> macros_;
  std::map<const StructType*, int> depth_;  // per added struct (add_struct)
  int include_depth_ = 0;                   // files being parsed, one inside the other
  TypeRegistry reg_;
};

}  // namespace encircle::introspection
