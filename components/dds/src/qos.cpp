#include "encircle/dds/qos.hpp"

#include <sstream>
#include <utility>

#include "encircle/dds/discovery.hpp"
#include "encircle/dds/error.hpp"

namespace encircle::dds {
namespace {

dds_duration_t to_dds(const std::optional<Duration>& d) { return d ? d->count() : DDS_INFINITY; }

std::optional<Duration> from_dds(dds_duration_t d) {
  if (d == DDS_INFINITY) return std::nullopt;
  return Duration{d};
}

std::string fmt_duration(const std::optional<Duration>& d) {
  if (!d) return "infinite";
  std::ostringstream os;
  const auto ns = d->count();
  if (ns % 1'000'000'000 == 0) os << ns / 1'000'000'000 << "s";
  else if (ns % 1'000'000 == 0) os << ns / 1'000'000 << "ms";
  else if (ns % 1'000 == 0) os << ns / 1'000 << "us";
  else os << ns << "ns";
  return os.str();
}

const char* name(Reliability r) { return r == Reliability::kReliable ? "RELIABLE" : "BEST_EFFORT"; }
const char* name(Durability d) {
  return d == Durability::kTransientLocal ? "TRANSIENT_LOCAL" : "VOLATILE";
}
const char* name(LivelinessKind l) {
  switch (l) {
    case LivelinessKind::kAutomatic: return "AUTOMATIC";
    case LivelinessKind::kManualByParticipant: return "MANUAL_BY_PARTICIPANT";
    case LivelinessKind::kManualByTopic: return "MANUAL_BY_TOPIC";
  }
  return "?";
}
const char* name(OwnershipKind o) { return o == OwnershipKind::kExclusive ? "EXCLUSIVE" : "SHARED"; }

// Infinite is the largest duration in the RxO ordering.
bool le(const std::optional<Duration>& a, const std::optional<Duration>& b) {
  if (!b) return true;
  if (!a) return false;
  return *a <= *b;
}

}  // namespace

Qos::Qos() : q_(dds_create_qos()) {}

Qos::Qos(const QosProfile& p) : q_(dds_create_qos()) {
  dds_qset_reliability(q_,
                       p.reliability == Reliability::kReliable ? DDS_RELIABILITY_RELIABLE
                                                               : DDS_RELIABILITY_BEST_EFFORT,
                       p.max_blocking_time.count());
  dds_qset_durability(q_, p.durability == Durability::kTransientLocal
                              ? DDS_DURABILITY_TRANSIENT_LOCAL
                              : DDS_DURABILITY_VOLATILE);
  dds_qset_history(q_, p.history == HistoryKind::kKeepAll ? DDS_HISTORY_KEEP_ALL : DDS_HISTORY_KEEP_LAST,
                   p.history == HistoryKind::kKeepAll ? 1 : p.depth);
  if (p.max_samples) {
    dds_qset_resource_limits(q_, *p.max_samples, DDS_LENGTH_UNLIMITED, *p.max_samples);
  }
  if (p.durability == Durability::kTransientLocal) {
    // As rmw_cyclonedds: the durability service keeps what the history keeps.
    dds_qset_durability_service(q_, 0,
                                p.history == HistoryKind::kKeepAll ? DDS_HISTORY_KEEP_ALL
                                                                   : DDS_HISTORY_KEEP_LAST,
                                p.history == HistoryKind::kKeepAll ? 1 : p.depth,
                                DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  }
  dds_qset_deadline(q_, to_dds(p.deadline));
  dds_qset_lifespan(q_, to_dds(p.lifespan));
  dds_qset_latency_budget(q_, p.latency_budget ? p.latency_budget->count() : 0);
  dds_liveliness_kind_t lk = DDS_LIVELINESS_AUTOMATIC;
  if (p.liveliness == LivelinessKind::kManualByParticipant) lk = DDS_LIVELINESS_MANUAL_BY_PARTICIPANT;
  if (p.liveliness == LivelinessKind::kManualByTopic) lk = DDS_LIVELINESS_MANUAL_BY_TOPIC;
  dds_qset_liveliness(q_, lk, to_dds(p.liveliness_lease));
  dds_qset_ownership(q_, p.ownership == OwnershipKind::kExclusive ? DDS_OWNERSHIP_EXCLUSIVE
                                                                  : DDS_OWNERSHIP_SHARED);
  if (p.ownership == OwnershipKind::kExclusive) dds_qset_ownership_strength(q_, p.ownership_strength);
  // A writer going away must not dispose: ROS 2 topics are keyless and samples stay meaningful.
  dds_qset_writer_data_lifecycle(q_, false);
}

Qos::Qos(Qos&& o) noexcept : q_(std::exchange(o.q_, nullptr)) {}
Qos& Qos::operator=(Qos&& o) noexcept {
  if (this != &o) {
    if (q_) dds_delete_qos(q_);
    q_ = std::exchange(o.q_, nullptr);
  }
  return *this;
}
Qos::~Qos() {
  if (q_) dds_delete_qos(q_);
}

std::vector<Incompatibility> check_compatibility(const QosProfile& w, const QosProfile& r) {
  std::vector<Incompatibility> out;
  auto add = [&](const char* policy, const std::string& detail) { out.push_back({policy, detail}); };
  if (w.reliability == Reliability::kBestEffort && r.reliability == Reliability::kReliable) {
    add("RELIABILITY", "writer offers BEST_EFFORT, reader requests RELIABLE");
  }
  if (w.durability == Durability::kVolatile && r.durability == Durability::kTransientLocal) {
    add("DURABILITY", "writer offers VOLATILE, reader requests TRANSIENT_LOCAL");
  }
  if (!le(w.deadline, r.deadline)) {
    add("DEADLINE", "writer offers a period of " + fmt_duration(w.deadline) +
                        ", reader requests at most " + fmt_duration(r.deadline));
  }
  const auto w_lb = w.latency_budget.value_or(Duration{0});
  const auto r_lb = r.latency_budget.value_or(Duration{0});
  if (w_lb > r_lb) {
    add("LATENCYBUDGET", "writer offers " + fmt_duration(w_lb) + ", reader requests at most " +
                             fmt_duration(r_lb));
  }
  if (static_cast<int>(w.liveliness) < static_cast<int>(r.liveliness)) {
    add("LIVELINESS", std::string("writer offers ") + name(w.liveliness) + ", reader requests " +
                          name(r.liveliness));
  } else if (!le(w.liveliness_lease, r.liveliness_lease)) {
    add("LIVELINESS", "writer offers a lease of " + fmt_duration(w.liveliness_lease) +
                          ", reader requests at most " + fmt_duration(r.liveliness_lease));
  }
  if (w.ownership != r.ownership) {
    add("OWNERSHIP", std::string("writer offers ") + name(w.ownership) + ", reader requests " +
                         name(r.ownership));
  }
  return out;
}

std::string policy_name(dds_qos_policy_id_t id) {
  switch (id) {
    case DDS_USERDATA_QOS_POLICY_ID: return "USERDATA";
    case DDS_DURABILITY_QOS_POLICY_ID: return "DURABILITY";
    case DDS_PRESENTATION_QOS_POLICY_ID: return "PRESENTATION";
    case DDS_DEADLINE_QOS_POLICY_ID: return "DEADLINE";
    case DDS_LATENCYBUDGET_QOS_POLICY_ID: return "LATENCYBUDGET";
    case DDS_OWNERSHIP_QOS_POLICY_ID: return "OWNERSHIP";
    case DDS_OWNERSHIPSTRENGTH_QOS_POLICY_ID: return "OWNERSHIPSTRENGTH";
    case DDS_LIVELINESS_QOS_POLICY_ID: return "LIVELINESS";
    case DDS_TIMEBASEDFILTER_QOS_POLICY_ID: return "TIMEBASEDFILTER";
    case DDS_PARTITION_QOS_POLICY_ID: return "PARTITION";
    case DDS_RELIABILITY_QOS_POLICY_ID: return "RELIABILITY";
    case DDS_DESTINATIONORDER_QOS_POLICY_ID: return "DESTINATIONORDER";
    case DDS_HISTORY_QOS_POLICY_ID: return "HISTORY";
    case DDS_RESOURCELIMITS_QOS_POLICY_ID: return "RESOURCELIMITS";
    case DDS_ENTITYFACTORY_QOS_POLICY_ID: return "ENTITYFACTORY";
    case DDS_WRITERDATALIFECYCLE_QOS_POLICY_ID: return "WRITERDATALIFECYCLE";
    case DDS_READERDATALIFECYCLE_QOS_POLICY_ID: return "READERDATALIFECYCLE";
    case DDS_TOPICDATA_QOS_POLICY_ID: return "TOPICDATA";
    case DDS_GROUPDATA_QOS_POLICY_ID: return "GROUPDATA";
    case DDS_TRANSPORTPRIORITY_QOS_POLICY_ID: return "TRANSPORTPRIORITY";
    case DDS_LIFESPAN_QOS_POLICY_ID: return "LIFESPAN";
    case DDS_DURABILITYSERVICE_QOS_POLICY_ID: return "DURABILITYSERVICE";
    case DDS_PROPERTY_QOS_POLICY_ID: return "PROPERTY";
    case DDS_TYPE_CONSISTENCY_ENFORCEMENT_QOS_POLICY_ID: return "TYPE_CONSISTENCY_ENFORCEMENT";
    case DDS_DATA_REPRESENTATION_QOS_POLICY_ID: return "DATA_REPRESENTATION";
    default: break;
  }
  return "UNKNOWN(" + std::to_string(static_cast<int>(id)) + ")";
}

std::string describe(const QosProfile& p) {
  std::ostringstream os;
  os << name(p.reliability) << ", " << name(p.durability) << ", ";
  if (p.history == HistoryKind::kKeepAll) {
    os << "KEEP_ALL";
    if (p.max_samples) os << " (max " << *p.max_samples << ")";
  } else {
    os << "KEEP_LAST " << p.depth;
  }
  if (p.deadline) os << ", deadline " << fmt_duration(p.deadline);
  if (p.lifespan) os << ", lifespan " << fmt_duration(p.lifespan);
  if (p.liveliness_lease) os << ", liveliness " << name(p.liveliness) << " " << fmt_duration(p.liveliness_lease);
  if (p.ownership == OwnershipKind::kExclusive) os << ", exclusive(" << p.ownership_strength << ")";
  return os.str();
}

QosProfile read_back(dds_entity_t entity) {
  Qos q;
  check(dds_get_qos(entity, q.get()), "dds_get_qos", "entity " + std::to_string(entity));
  return profile_from_qos(q.get());
}

QosProfile profile_from_qos(const dds_qos_t* qp) {
  struct View {
    const dds_qos_t* q;
    const dds_qos_t* get() const { return q; }
  } q{qp};
  QosProfile p;
  dds_reliability_kind_t rk;
  dds_duration_t mbt;
  if (dds_qget_reliability(q.get(), &rk, &mbt)) {
    p.reliability = rk == DDS_RELIABILITY_RELIABLE ? Reliability::kReliable : Reliability::kBestEffort;
    p.max_blocking_time = Duration{mbt};
  }
  dds_durability_kind_t dk;
  if (dds_qget_durability(q.get(), &dk)) {
    p.durability = dk == DDS_DURABILITY_VOLATILE ? Durability::kVolatile : Durability::kTransientLocal;
  }
  dds_history_kind_t hk;
  int32_t depth;
  if (dds_qget_history(q.get(), &hk, &depth)) {
    p.history = hk == DDS_HISTORY_KEEP_ALL ? HistoryKind::kKeepAll : HistoryKind::kKeepLast;
    p.depth = depth;
  }
  int32_t ms, mi, mspi;
  if (dds_qget_resource_limits(q.get(), &ms, &mi, &mspi) && ms != DDS_LENGTH_UNLIMITED) p.max_samples = ms;
  dds_duration_t d;
  if (dds_qget_deadline(q.get(), &d)) p.deadline = from_dds(d);
  if (dds_qget_lifespan(q.get(), &d)) p.lifespan = from_dds(d);
  if (dds_qget_latency_budget(q.get(), &d) && d != 0) p.latency_budget = Duration{d};
  dds_liveliness_kind_t lk;
  if (dds_qget_liveliness(q.get(), &lk, &d)) {
    p.liveliness = lk == DDS_LIVELINESS_AUTOMATIC ? LivelinessKind::kAutomatic
                   : lk == DDS_LIVELINESS_MANUAL_BY_PARTICIPANT ? LivelinessKind::kManualByParticipant
                                                                : LivelinessKind::kManualByTopic;
    p.liveliness_lease = from_dds(d);
  }
  dds_ownership_kind_t ok;
  if (dds_qget_ownership(q.get(), &ok)) {
    p.ownership = ok == DDS_OWNERSHIP_EXCLUSIVE ? OwnershipKind::kExclusive : OwnershipKind::kShared;
  }
  int32_t strength;
  if (dds_qget_ownership_strength(q.get(), &strength)) p.ownership_strength = strength;
  return p;
}

}  // namespace encircle::dds
