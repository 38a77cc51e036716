#include "encircle/dds/participant.hpp"

#include <cstdlib>
#include <filesystem>
#include <map>
#include <stdexcept>

#include "encircle/dds/error.hpp"
#include "encircle/dds/qos.hpp"

#ifndef ENCIRCLE_INSTALLED_QOS_DIR
#define ENCIRCLE_INSTALLED_QOS_DIR ""
#endif
#ifndef ENCIRCLE_SOURCE_QOS_DIR
#define ENCIRCLE_SOURCE_QOS_DIR ""
#endif

namespace encircle::dds {

// ---- domains: one dds_create_domain per (process, domain id), shared by its participants ----
struct Participant::DomainRef {
  dds_domainid_t id;
  std::string config;
  Entity domain;
};

namespace {

std::mutex g_domains_mu;
std::map<dds_domainid_t, std::weak_ptr<Participant::DomainRef>>& domains() {
  static std::map<dds_domainid_t, std::weak_ptr<Participant::DomainRef>> m;
  return m;
}

bool is_xml(const std::string& s) {
  const auto p = s.find_first_not_of(" \t\r\n");
  return p != std::string::npos && s[p] == '<';
}

// Turns a path / URI / XML (comma-separated list) into Cyclone's config string, checking files.
std::string resolve_config(const std::string& spec) {
  if (is_xml(spec)) return spec;
  std::string out;
  std::size_t start = 0;
  while (start <= spec.size()) {
    std::size_t comma = spec.find(',', start);
    if (comma == std::string::npos) comma = spec.size();
    std::string item = spec.substr(start, comma - start);
    start = comma + 1;
    if (item.empty()) continue;
    if (!is_xml(item)) {
      std::string path = item.rfind("file://", 0) == 0 ? item.substr(7) : item;
      std::error_code ec;
      if (!std::filesystem::is_regular_file(path, ec)) {
        throw std::runtime_error("Cyclone DDS config '" + path + "' does not exist or is not a file");
      }
      item = "file://" + std::filesystem::absolute(path).string();
    }
    out += (out.empty() ? "" : ",") + item;
    if (comma == spec.size()) break;
  }
  return out;
}

template <class S>
void on_incompat(dds_entity_t e, S st, void* arg, EndpointEventKind k) {
  auto* p = static_cast<Participant*>(arg);
  p->push_event(EndpointEvent{k, topic_name_of(e), e, policy_name(static_cast<dds_qos_policy_id_t>(st.last_policy_id)),
                              static_cast<std::int32_t>(st.total_count), 0});
}

void cb_offered_incompat(dds_entity_t e, const dds_offered_incompatible_qos_status_t st, void* arg) {
  on_incompat(e, st, arg, EndpointEventKind::kOfferedIncompatibleQos);
}
void cb_requested_incompat(dds_entity_t e, const dds_requested_incompatible_qos_status_t st, void* arg) {
  on_incompat(e, st, arg, EndpointEventKind::kRequestedIncompatibleQos);
}
void cb_offered_deadline(dds_entity_t e, const dds_offered_deadline_missed_status_t st, void* arg) {
  static_cast<Participant*>(arg)->push_event(
      {EndpointEventKind::kOfferedDeadlineMissed, topic_name_of(e), e, "",
       static_cast<std::int32_t>(st.total_count), 0});
}
void cb_requested_deadline(dds_entity_t e, const dds_requested_deadline_missed_status_t st, void* arg) {
  static_cast<Participant*>(arg)->push_event(
      {EndpointEventKind::kRequestedDeadlineMissed, topic_name_of(e), e, "",
       static_cast<std::int32_t>(st.total_count), 0});
}
void cb_liveliness_changed(dds_entity_t e, const dds_liveliness_changed_status_t st, void* arg) {
  static_cast<Participant*>(arg)->push_event(
      {EndpointEventKind::kLivelinessChanged, topic_name_of(e), e, "",
       static_cast<std::int32_t>(st.not_alive_count), static_cast<std::int32_t>(st.alive_count)});
}
void cb_liveliness_lost(dds_entity_t e, const dds_liveliness_lost_status_t st, void* arg) {
  static_cast<Participant*>(arg)->push_event({EndpointEventKind::kLivelinessLost, topic_name_of(e), e,
                                              "", static_cast<std::int32_t>(st.total_count), 0});
}
void cb_pub_matched(dds_entity_t e, const dds_publication_matched_status_t st, void* arg) {
  static_cast<Participant*>(arg)->push_event(
      {EndpointEventKind::kPublicationMatched, topic_name_of(e), e, "",
       static_cast<std::int32_t>(st.total_count), static_cast<std::int32_t>(st.current_count)});
}
void cb_sub_matched(dds_entity_t e, const dds_subscription_matched_status_t st, void* arg) {
  static_cast<Participant*>(arg)->push_event(
      {EndpointEventKind::kSubscriptionMatched, topic_name_of(e), e, "",
       static_cast<std::int32_t>(st.total_count), static_cast<std::int32_t>(st.current_count)});
}

}  // namespace

std::string default_cyclone_config() {
  if (const char* env = std::getenv("ENCIRCLE_DDS_CONFIG"); env && *env) return env;
  const std::string file = "cyclonedds-loopback.xml";
  for (const std::string& dir : {std::string(ENCIRCLE_INSTALLED_QOS_DIR), std::string(ENCIRCLE_SOURCE_QOS_DIR)}) {
    if (dir.empty()) continue;
    std::error_code ec;
    if (std::filesystem::is_regular_file(dir + "/" + file, ec)) return dir + "/" + file;
  }
  throw std::runtime_error(
      "no Cyclone DDS config given and the default qos/cyclonedds-loopback.xml was not found; set "
      "ENCIRCLE_DDS_CONFIG");
}

std::string EndpointEvent::describe() const {
  switch (kind) {
    case EndpointEventKind::kOfferedIncompatibleQos:
      return topic + ": writer found a reader requesting incompatible QoS; no samples will reach it "
                     "(policy: " + policy + ", " + std::to_string(total_count) + " so far)";
    case EndpointEventKind::kRequestedIncompatibleQos:
      return topic + ": reader found a writer offering incompatible QoS; no samples will be received "
                     "from it (policy: " + policy + ", " + std::to_string(total_count) + " so far)";
    case EndpointEventKind::kOfferedDeadlineMissed:
      return topic + ": writer missed its offered deadline (" + std::to_string(total_count) + " total)";
    case EndpointEventKind::kRequestedDeadlineMissed:
      return topic + ": no sample within the requested deadline (" + std::to_string(total_count) + " total)";
    case EndpointEventKind::kLivelinessChanged:
      return topic + ": writer liveliness changed (alive " + std::to_string(current_count) +
             ", not alive " + std::to_string(total_count) + ")";
    case EndpointEventKind::kLivelinessLost:
      return topic + ": writer lost liveliness (" + std::to_string(total_count) + " total)";
    case EndpointEventKind::kPublicationMatched:
      return topic + ": writer now matched with " + std::to_string(current_count) + " reader(s)";
    case EndpointEventKind::kSubscriptionMatched:
      return topic + ": reader now matched with " + std::to_string(current_count) + " writer(s)";
  }
  return topic;
}

Participant::Participant(const ParticipantOptions& o) : domain_id_(o.domain_id) {
  std::string config = resolve_config(o.cyclone_config.empty() ? default_cyclone_config() : o.cyclone_config);
  if (!o.extra_config.empty()) config += "," + o.extra_config;
  {
    std::lock_guard lk(g_domains_mu);
    auto& slot = domains()[o.domain_id];
    domain_ = slot.lock();
    if (domain_) {
      if (domain_->config != config) {
        throw std::runtime_error("DDS domain " + std::to_string(o.domain_id) +
                                 " already exists in this process with a different Cyclone config");
      }
    } else {
      auto ref = std::make_shared<DomainRef>();
      ref->id = o.domain_id;
      ref->config = config;
      const dds_entity_t d = dds_create_domain(o.domain_id, config.c_str());
      check(d, "dds_create_domain", "domain " + std::to_string(o.domain_id));
      ref->domain = Entity(d);
      domain_ = ref;
      slot = ref;
    }
  }
  dds_listener_t* l = dds_create_listener(this);
  dds_lset_offered_incompatible_qos(l, cb_offered_incompat);
  dds_lset_requested_incompatible_qos(l, cb_requested_incompat);
  dds_lset_offered_deadline_missed(l, cb_offered_deadline);
  dds_lset_requested_deadline_missed(l, cb_requested_deadline);
  dds_lset_liveliness_changed(l, cb_liveliness_changed);
  dds_lset_liveliness_lost(l, cb_liveliness_lost);
  dds_lset_publication_matched(l, cb_pub_matched);
  dds_lset_subscription_matched(l, cb_sub_matched);
  const dds_entity_t pp = dds_create_participant(o.domain_id, nullptr, l);
  dds_delete_listener(l);
  check(pp, "dds_create_participant", "domain " + std::to_string(o.domain_id));
  entity_ = Entity(pp);
}

Participant::~Participant() {
  // Delete the participant (and its children, whose listeners point here) before the domain.
  entity_.reset();
  std::lock_guard lk(g_domains_mu);
  domain_.reset();
}

std::vector<EndpointEvent> Participant::take_events() {
  std::lock_guard lk(mu_);
  return std::exchange(events_, {});
}

void Participant::set_event_callback(std::function<void(const EndpointEvent&)> cb) {
  std::lock_guard lk(mu_);
  callback_ = std::move(cb);
}

void Participant::push_event(EndpointEvent e) {
  std::lock_guard lk(mu_);
  if (callback_) callback_(e);
  if (events_.size() < 10000) events_.push_back(std::move(e));
}

std::string topic_name_of(dds_entity_t endpoint) {
  const dds_entity_t t = dds_get_topic(endpoint);
  if (t < 0) return "entity " + std::to_string(endpoint);
  char buf[256];
  if (dds_get_name(t, buf, sizeof buf) < 0) return "entity " + std::to_string(endpoint);
  return buf;
}

}  // namespace encircle::dds
