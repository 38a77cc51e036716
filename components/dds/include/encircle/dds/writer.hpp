#pragma once
/// @file
/// Writer<T>: a typed writer on one topic.
#include "encircle/dds/endpoint.hpp"
#include "encircle/dds/type_support.hpp"

namespace encircle::dds {

/// Typed writer. T is an idlc C struct with a TypeSupport specialisation (msg.hpp).
template <DdsType T>
class Writer : public WriterCore {
 public:
  Writer(Participant& p, std::string topic, const QosProfile& qos)
      : WriterCore(p, TypeSupport<T>::descriptor(), std::move(topic), qos) {}
  void write(const T& sample) { write_raw(&sample); }
  void write(const T& sample, Time source_timestamp) { write_raw(&sample, source_timestamp); }
};

}  // namespace encircle::dds
