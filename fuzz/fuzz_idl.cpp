// IDL text as a recording's "omgidl" schema carries it (an MCAP file from anywhere): the lexer,
// preprocessor subset and parser refuse anything malformed with IdlError ("file:line:column: ..."),
// never crash or recurse without bound. A registry that parses gives schema_idl() text that parses
// again to the same type names.
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "encircle/core/check.hpp"
#include "encircle/introspection/type_registry.hpp"

using namespace encircle::introspection;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  TypeRegistry r;
  try {
    r = TypeRegistry::from_text(text, "fuzz.idl");
  } catch (const IdlError&) {
    return 0;
  }
  for (const auto& name : r.type_names()) {
    const std::string schema = r.schema_idl(name);
    TypeRegistry again;
    try {
      again = TypeRegistry::from_text(schema, "schema.idl");
    } catch (const IdlError&) {
      std::abort();  // our own schema text must parse
    }
    if (!again.find(name)) std::abort();
  }
  return 0;
}
