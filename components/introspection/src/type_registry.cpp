// TypeRegistry: the registry of parsed IDL types and constants, and its builder (which sources to
// parse, includes, redefinitions). The lexer is idl_lexer.cpp, the parser idl_parser.cpp.
#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "encircle/core/check.hpp"
#include "encircle/introspection/type_registry.hpp"
#include "registry_builder.hpp"

namespace encircle::introspection {

IdlError::IdlError(SourceLocation where, const std::string& message)
    : std::runtime_error(where.str() + ": " + message),
      where_(std::move(where)),
      message_(message) {}

void RegistryBuilder::parse_file(const fs::path& path) {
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

void RegistryBuilder::parse_memory(std::size_t index) {
  const std::string key = "mem:" + std::to_string(index);
  if (done_.count(key)) return;
  done_.insert(key);
  parse(memory_[index].name, memory_[index].text, fs::path());
}

void RegistryBuilder::include(const std::string& target, const fs::path& from_dir,
                              const SourceLocation& at) {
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

void RegistryBuilder::add_struct(std::shared_ptr<StructType> s) {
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
  int d = 0;
  for (const auto& f : s->fields) d = std::max(d, depth(f.type));
  if (d + 1 > kMaxIdlNesting) {  // the parser refuses such a member first; this is the backstop
    throw IdlError(s->location, "struct '" + s->name + "' nests " + std::to_string(d + 1) +
                                    " levels deep; at most " + std::to_string(kMaxIdlNesting) +
                                    " are accepted");
  }
  depth_[s.get()] = d + 1;
  reg_.structs_.emplace(s->name, std::move(s));
}

int RegistryBuilder::depth(const TypeSpec& t) const {
  switch (t.kind) {
    case TypeSpec::Kind::kPrimitive:
    case TypeSpec::Kind::kString:
      return 0;
    case TypeSpec::Kind::kSequence:
    case TypeSpec::Kind::kArray:
      return t.element ? 1 + depth(*t.element) : 1;
    case TypeSpec::Kind::kStruct: {
      const auto it = depth_.find(t.struct_type.get());
      return it == depth_.end() ? 1 : it->second;
    }
  }
  return 0;
}

void RegistryBuilder::add_constant(Constant c) {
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

std::shared_ptr<const StructType> RegistryBuilder::find_struct(const std::string& name) const {
  auto it = reg_.structs_.find(name);
  return it == reg_.structs_.end() ? nullptr : it->second;
}

const Constant* RegistryBuilder::find_constant(const std::string& name) const {
  auto it = reg_.constants_.find(name);
  return it == reg_.constants_.end() ? nullptr : &it->second;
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
