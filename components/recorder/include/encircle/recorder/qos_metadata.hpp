#pragma once
/// @file
/// QoS at the edges of a recording: the writers' QoS stored in a channel's metadata
/// ("qos.<policy>" = value, docs/bag-format.md) and read back for replay, the reader QoS the
/// recorder needs to match every writer of a topic, and the name of the qos/profiles.yaml profile
/// a discovered QoS corresponds to.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "encircle/bag/types.hpp"
#include "encircle/dds/qos.hpp"

namespace encircle::recorder {

/// The policies of q as channel metadata values, every policy explicit: ("reliability",
/// "best_effort"), ("max_blocking_time", "100ms"), ("durability", "volatile"), ("history",
/// "keep_last 2" | "keep_all"), ("max_samples", "unlimited" | "N"), ("deadline", "500ms" |
/// "infinite"), ("lifespan", ...), ("latency_budget", ...), ("liveliness", "automatic" |
/// "manual_by_participant" | "manual_by_topic"), ("liveliness_lease", ...), ("ownership",
/// "shared" | "exclusive"), ("ownership_strength", "N"). profile names it (may be empty).
bag::QosDescription describe_qos(const dds::QosProfile& q, const std::string& profile = "");

/// The QoS recorded in a channel's metadata (inverse of describe_qos; name = qos_profile). A
/// policy that is absent keeps the value of `defaults`. Throws encircle::InvalidArgument naming the
/// topic, the key and the value when a value does not parse.
dds::QosProfile qos_from_metadata(const bag::ChannelInfo& channel, const dds::QosProfile& defaults);

/// True when the channel's metadata records at least the reliability policy (a recording made by
/// `encircle record`; other writers may store no QoS).
bool has_recorded_qos(const bag::ChannelInfo& channel);

/// A reader QoS that every writer in `writers` can serve (DDS request-vs-offered, qos.hpp):
/// reliable only if all writers are reliable, transient_local only if all are (so latched samples
/// are delivered), no deadline, the largest latency budget offered, automatic liveliness with an
/// infinite lease, the ownership of the first writer, keep_last with a depth of at least
/// min_depth and at least every keep_last writer's depth. Throws encircle::InvalidArgument for an
/// empty list or min_depth < 1.
dds::QosProfile reader_qos_for(const std::vector<dds::QosProfile>& writers, std::int32_t min_depth);

/// The name of the first profile whose policies equal q's (name and doc ignored), "" if none.
std::string match_profile(const dds::QosProfile& q, const std::vector<dds::QosProfile>& known);

/// A duration as the profiles file writes it: "500ms", "2s", "15us", "7ns", "infinite".
std::string format_duration(const std::optional<Duration>& d);

}  // namespace encircle::recorder
