// Deployment manifests (YAML, from a user or a site overlay): any text is refused with a
// ConfigurationError listing every problem with file:line, never a crash or a yaml-cpp exception
// leaking through. With ENCIRCLE_FUZZ_VALIDATE (the replay build, which links every component) a
// manifest that parses is also validated whole: every component's parameters, ports and QoS.
#include <cstdint>
#include <string>

#include "encircle/runtime/diagnostic.hpp"
#include "encircle/runtime/manifest.hpp"
#include "encircle/runtime/registry.hpp"

using namespace encircle::runtime;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  Manifest m;
  try {
    m = load_manifest_string(text, "fuzz.yaml");
  } catch (const ConfigurationError&) {
    return 0;
  }
#ifdef ENCIRCLE_FUZZ_VALIDATE
  try {
    (void)validate(std::move(m), component_registry());
  } catch (const ConfigurationError&) {
  }
#endif
  return 0;
}
