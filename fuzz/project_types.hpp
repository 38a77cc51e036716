#pragma once
// The project's IDL types for the CDR and JSON harnesses, loaded once per process; byte 0 of an
// input picks one by index into the sorted names.
#include <cstdint>
#include <string>
#include <vector>

#include "encircle/introspection/type_registry.hpp"

namespace encircle::fuzz {

struct ProjectTypes {
  introspection::TypeRegistry registry =
      introspection::TypeRegistry::from_paths({ENCIRCLE_SOURCE_DIR "/idl"});
  std::vector<std::string> names = registry.type_names();
  const std::string& pick(std::uint8_t byte) const { return names[byte % names.size()]; }
};

inline const ProjectTypes& project_types() {
  static const ProjectTypes t;
  return t;
}

}  // namespace encircle::fuzz
