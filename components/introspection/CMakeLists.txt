# encircle::introspection — the topic types at run time: a parser for the IDL subset of idl/
# (TypeRegistry), a bounds-checked CDR (XCDR1) walker that prints, validates and extracts fields
# (CdrDecoder), and the self-contained IDL a recording embeds. Plain C++: no DDS.
encircle_add_library(NAME introspection EXPORTED
  SOURCES
    src/types.cpp
    src/idl_lexer.cpp
    src/idl_parser.cpp
    src/type_registry.cpp
    src/schema_idl.cpp
    src/cdr.cpp
    src/json.cpp
  PUBLIC_DEPS encircle::core nlohmann_json::nlohmann_json)
# TypeRegistry::default_paths(): the source tree's idl/ for developer builds, else the installed copy.
target_compile_definitions(encircle_introspection PRIVATE
  ENCIRCLE_IDL_SOURCE_DIR="${PROJECT_SOURCE_DIR}/idl"
  ENCIRCLE_IDL_INSTALL_DIR="${CMAKE_INSTALL_FULL_DATADIR}/encircle/idl")
