#pragma once
/// @file
/// Untyped reader and writer cores (entity ownership, QoS, status, waiting); the typed Reader<T> /
/// Writer<T> are thin templates over them so that little code is instantiated per type.
#include <dds/dds.h>

#include <cstdint>
#include <string>
#include <string_view>

#include "encircle/core/time.hpp"
#include "encircle/dds/entity.hpp"
#include "encircle/dds/participant.hpp"
#include "encircle/dds/qos.hpp"
#include "encircle/dds/status.hpp"

namespace encircle::dds {

/// Owns a topic and one writer on it.
///
/// `user_data` (optional) goes into the endpoint's USER_DATA QoS, which discovery carries to every
/// remote participant: a deployment tags its own endpoints so that a peer can count which of its
/// matches are the deployment's and which are observers (`encircle echo`, a test's reader).
class WriterCore {
 public:
  WriterCore(Participant& p, const dds_topic_descriptor_t* desc, std::string topic,
             const QosProfile& qos, std::string_view user_data = {});
  /// Writes with Cyclone's wall-clock source timestamp.
  void write_raw(const void* sample);
  /// Writes with an explicit source timestamp (simulation time in lockstep runs).
  void write_raw(const void* sample, Time source_timestamp);

  MatchedStatus matched() const { return publication_matched(writer_.get()); }
  /// How many currently matched readers carry USER_DATA beginning with `prefix`.
  int matched_with_user_data(std::string_view prefix) const;
  IncompatibleQosStatus incompatible_qos() const { return offered_incompatible_qos(writer_.get()); }
  DeadlineMissedStatus deadline_missed() const { return offered_deadline_missed(writer_.get()); }
  /// Blocks until at least n readers are matched or the timeout passes; true if matched.
  bool wait_for_readers(int n, Duration timeout) const;
  /// Blocks until every matched reliable reader acknowledged everything written; true if so.
  bool wait_for_acks(Duration timeout) const;

  dds_entity_t handle() const { return writer_.get(); }
  const std::string& topic() const { return topic_name_; }
  const QosProfile& qos() const { return qos_; }
  std::uint64_t written() const { return written_; }

 private:
  std::string topic_name_;
  QosProfile qos_;
  Entity topic_;
  Entity writer_;
  std::uint64_t written_ = 0;
};

/// Owns a topic, one reader on it and a read condition (triggers while any sample is present).
/// `user_data` as for WriterCore.
class ReaderCore {
 public:
  ReaderCore(Participant& p, const dds_topic_descriptor_t* desc, std::string topic,
             const QosProfile& qos, std::string_view user_data = {});

  MatchedStatus matched() const { return subscription_matched(reader_.get()); }
  /// How many currently matched writers carry USER_DATA beginning with `prefix`.
  int matched_with_user_data(std::string_view prefix) const;
  IncompatibleQosStatus incompatible_qos() const {
    return requested_incompatible_qos(reader_.get());
  }
  DeadlineMissedStatus deadline_missed() const { return requested_deadline_missed(reader_.get()); }
  LivelinessChangedStatus liveliness() const { return liveliness_changed(reader_.get()); }
  SampleLostStatus sample_lost() const { return dds::sample_lost(reader_.get()); }
  /// Blocks until at least n writers are matched or the timeout passes; true if matched.
  bool wait_for_writers(int n, Duration timeout) const;
  /// Blocks until a sample is available or the timeout passes; true if data is available.
  bool wait_for_data(Duration timeout) const;

  dds_entity_t handle() const { return reader_.get(); }
  /// The read condition (any sample state): attach it to an executor's waitset.
  dds_entity_t read_condition() const { return condition_.get(); }
  const std::string& topic() const { return topic_name_; }
  const QosProfile& qos() const { return qos_; }

 private:
  std::string topic_name_;
  QosProfile qos_;
  Entity topic_;
  Entity reader_;
  Entity condition_;
  Entity waitset_;
};

}  // namespace encircle::dds
