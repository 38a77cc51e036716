// JSON text as the Redis bridge and `encircle pub` receive it, encoded to CDR for a type: any text
// is refused with a named error (JsonError, nlohmann's parse_error, InvalidArgument for base64)
// or gives a sample the decoder accepts. Input: byte 0 picks the type, the rest is JSON text.
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "encircle/core/check.hpp"
#include "encircle/introspection/cdr.hpp"
#include "encircle/introspection/json.hpp"
#include "encircle/introspection/type_registry.hpp"
#include "project_types.hpp"

using namespace encircle::introspection;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const auto& t = encircle::fuzz::project_types();
  const auto type = t.registry.at(t.pick(data[0]));
  const std::string_view text(reinterpret_cast<const char*>(data + 1), size - 1);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error&) {
    return 0;
  }
  for (const bool from_text : {false, true}) {
    std::vector<std::uint8_t> cdr;
    try {
      cdr = json_to_cdr(*type, j, JsonToCdrOptions{from_text});
    } catch (const JsonError&) {
      continue;
    } catch (const encircle::InvalidArgument&) {  // base64 of an octet sequence
      continue;
    }
    if (CdrDecoder(type).validate(cdr)) std::abort();  // what we encode must decode
  }
  return 0;
}
