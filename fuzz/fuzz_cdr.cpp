// CDR samples as they arrive from the network (DDS data, `encircle echo`, the Redis bridge's
// JSON, recordings): the introspection decoder must refuse any byte string with CdrError and never
// read outside it. Input: byte 0 picks one of the project's IDL types, the rest is the sample.
// Properties checked beyond "no crash": a sample validate() accepts decodes to YAML and JSON, and
// its JSON encodes back to CDR that validates and decodes to the same JSON (round trip).
#include <cstdint>
#include <cstdlib>
#include <span>
#include <string>
#include <vector>

#include "encircle/introspection/cdr.hpp"
#include "encircle/introspection/json.hpp"
#include "encircle/introspection/type_registry.hpp"
#include "project_types.hpp"

using namespace encircle::introspection;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const auto& t = encircle::fuzz::project_types();
  const std::string& name = t.pick(data[0]);
  const std::span<const std::uint8_t> sample(data + 1, size - 1);
  const CdrDecoder decoder(t.registry, name);
  if (decoder.validate(sample)) return 0;  // refused, with a CdrError value: fine
  (void)decoder.to_yaml(sample);
  const nlohmann::json j = cdr_to_json(decoder.type(), sample);
  const std::vector<std::uint8_t> again = json_to_cdr(decoder.type(), j);
  if (decoder.validate(again)) std::abort();                  // our own encoding must decode
  if (cdr_to_json(decoder.type(), again) != j) std::abort();  // and mean the same
  return 0;
}
