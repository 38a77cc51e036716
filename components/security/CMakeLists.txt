# encircle::security — DDS Security (OMG DDS Security 1.1, Cyclone's builtin plugins) generated from
# a deployment manifest: the identity and permissions CAs, a key and certificate per host, the
# governance document and each host's permissions document (signed S/MIME), their checks, and the
# Cyclone configuration that starts a participant secured (docs/security.md). OpenSSL's libcrypto.
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)
encircle_add_library(NAME security
  SOURCES
    src/pki.cpp
    src/policy.cpp
    src/store.cpp
    src/cyclone_log.cpp
  PUBLIC_DEPS encircle::runtime
  PRIVATE_DEPS OpenSSL::Crypto ${CMAKE_DL_LIBS})
