#pragma once
/// @file
/// Maps an idlc-generated C struct to its topic descriptor. Specialisations are declared for every
/// project type in msg.hpp with ENCIRCLE_DDS_TYPE.
#include <dds/dds.h>

namespace encircle::dds {

/// TypeSupport<T>::descriptor() is the idlc topic descriptor of T.
template <class T>
struct TypeSupport;

template <class T>
concept DdsType = requires { TypeSupport<T>::descriptor(); };

}  // namespace encircle::dds

/// Declares TypeSupport for the idlc C type CTYPE (whose descriptor is CTYPE##_desc).
#define ENCIRCLE_DDS_TYPE(CTYPE)                                                       \
  template <>                                                                          \
  struct encircle::dds::TypeSupport<CTYPE> {                                           \
    static const dds_topic_descriptor_t* descriptor() { return &CTYPE##_desc; }        \
    static const char* type_name() { return CTYPE##_desc.m_typename; }                 \
  };
