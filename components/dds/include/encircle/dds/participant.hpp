#pragma once
/// @file
/// Domain and participant. A participant is always created on a domain configured explicitly
/// with a Cyclone config (never Cyclone's built-in default, which would use an external
/// interface and multicast): by default the shipped loopback config.
#include <dds/dds.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "encircle/dds/entity.hpp"

namespace encircle::dds {

/// Kinds of endpoint status changes the layer reports (from Cyclone listeners).
enum class EndpointEventKind {
  kOfferedIncompatibleQos,    ///< a writer found a reader it cannot serve
  kRequestedIncompatibleQos,  ///< a reader found a writer it cannot accept
  kOfferedDeadlineMissed,
  kRequestedDeadlineMissed,
  kLivelinessChanged,
  kLivelinessLost,
  kPublicationMatched,
  kSubscriptionMatched,
};

/// One status change on one endpoint, reported on a Cyclone thread, queued for the owner.
struct EndpointEvent {
  EndpointEventKind kind;
  std::string topic;   ///< topic name of the endpoint
  dds_entity_t entity; ///< the reader or writer
  std::string policy;  ///< incompatible QoS: the DDS policy name (e.g. "RELIABILITY")
  std::int32_t total_count = 0;
  std::int32_t current_count = 0;  ///< matched / alive counts where applicable
  std::string describe() const;    ///< one line for logs
};

struct ParticipantOptions {
  dds_domainid_t domain_id = 0;
  /// Cyclone configuration: a file path, a file:// URI or an XML fragment; several separated by
  /// commas (as CYCLONEDDS_URI). Empty: default_cyclone_config().
  std::string cyclone_config;
  /// Extra XML appended to the config (e.g. loss emulation), may be empty.
  std::string extra_config;
};

/// The config file used when none is given: $ENCIRCLE_DDS_CONFIG if set, else the installed
/// share/encircle/qos/cyclonedds-loopback.xml, else the source tree's qos/ copy.
std::string default_cyclone_config();

/// A domain participant with its own status-event queue. Not copyable; movable.
class Participant {
 public:
  explicit Participant(const ParticipantOptions& options = {});
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  dds_entity_t handle() const { return entity_.get(); }
  dds_domainid_t domain_id() const { return domain_id_; }

  /// Takes the status events queued since the last call (thread-safe).
  std::vector<EndpointEvent> take_events();
  /// Called on Cyclone's thread for every event as well (must not block); optional.
  void set_event_callback(std::function<void(const EndpointEvent&)> cb);

  /// Internal: Cyclone listener entry point.
  void push_event(EndpointEvent e);

 struct DomainRef;  ///< internal: a process-wide configured domain

 private:
  std::shared_ptr<DomainRef> domain_;
  Entity entity_;
  dds_domainid_t domain_id_;
  std::mutex mu_;
  std::vector<EndpointEvent> events_;
  std::function<void(const EndpointEvent&)> callback_;
};

/// Name of a reader's/writer's topic (for messages).
std::string topic_name_of(dds_entity_t endpoint);

}  // namespace encircle::dds
