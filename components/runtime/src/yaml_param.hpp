#pragma once
// Internal to encircle::runtime: YAML nodes as ParamNode (with file:line), shared by the manifest
// loader and the per-site overrides.
#include <yaml-cpp/yaml.h>

#include <string>

#include "encircle/runtime/params.hpp"

namespace encircle::runtime::detail {
/// Throws ConfigurationError naming `file` and the line of a map key that is not a plain scalar.
ParamNode to_param_node(const YAML::Node& n, const std::string& file);
/// The text of a map key. YAML allows any node as a key (`{[a, b]: 1}`, `? {x: 1}`, `~: 2`); a
/// manifest, overlay or parameter map only has names, so anything else is a ConfigurationError
/// "file:line: a map key must be a plain name, not a sequence" (yaml-cpp's own conversion would
/// throw TypedBadConversion without a file).
std::string map_key(const YAML::Node& key, const std::string& file);
}  // namespace encircle::runtime::detail
