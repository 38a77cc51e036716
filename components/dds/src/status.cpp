#include "encircle/dds/status.hpp"

#include "encircle/dds/error.hpp"
#include "encircle/dds/participant.hpp"
#include "encircle/dds/qos.hpp"

namespace encircle::dds {

MatchedStatus publication_matched(dds_entity_t w) {
  dds_publication_matched_status_t st;
  check(dds_get_publication_matched_status(w, &st), "dds_get_publication_matched_status",
        topic_name_of(w));
  return {static_cast<std::int32_t>(st.total_count), static_cast<std::int32_t>(st.current_count)};
}
MatchedStatus subscription_matched(dds_entity_t r) {
  dds_subscription_matched_status_t st;
  check(dds_get_subscription_matched_status(r, &st), "dds_get_subscription_matched_status",
        topic_name_of(r));
  return {static_cast<std::int32_t>(st.total_count), static_cast<std::int32_t>(st.current_count)};
}
IncompatibleQosStatus offered_incompatible_qos(dds_entity_t w) {
  dds_offered_incompatible_qos_status_t st;
  check(dds_get_offered_incompatible_qos_status(w, &st), "dds_get_offered_incompatible_qos_status",
        topic_name_of(w));
  return {static_cast<std::int32_t>(st.total_count),
          st.total_count ? policy_name(static_cast<dds_qos_policy_id_t>(st.last_policy_id))
                         : std::string()};
}
IncompatibleQosStatus requested_incompatible_qos(dds_entity_t r) {
  dds_requested_incompatible_qos_status_t st;
  check(dds_get_requested_incompatible_qos_status(r, &st),
        "dds_get_requested_incompatible_qos_status", topic_name_of(r));
  return {static_cast<std::int32_t>(st.total_count),
          st.total_count ? policy_name(static_cast<dds_qos_policy_id_t>(st.last_policy_id))
                         : std::string()};
}
DeadlineMissedStatus offered_deadline_missed(dds_entity_t w) {
  dds_offered_deadline_missed_status_t st;
  check(dds_get_offered_deadline_missed_status(w, &st), "dds_get_offered_deadline_missed_status",
        topic_name_of(w));
  return {static_cast<std::int32_t>(st.total_count)};
}
DeadlineMissedStatus requested_deadline_missed(dds_entity_t r) {
  dds_requested_deadline_missed_status_t st;
  check(dds_get_requested_deadline_missed_status(r, &st),
        "dds_get_requested_deadline_missed_status", topic_name_of(r));
  return {static_cast<std::int32_t>(st.total_count)};
}
LivelinessChangedStatus liveliness_changed(dds_entity_t r) {
  dds_liveliness_changed_status_t st;
  check(dds_get_liveliness_changed_status(r, &st), "dds_get_liveliness_changed_status",
        topic_name_of(r));
  return {static_cast<std::int32_t>(st.alive_count), static_cast<std::int32_t>(st.not_alive_count)};
}

SampleLostStatus sample_lost(dds_entity_t r) {
  dds_sample_lost_status_t st;
  check(dds_get_sample_lost_status(r, &st), "dds_get_sample_lost_status", topic_name_of(r));
  return {static_cast<std::int32_t>(st.total_count)};
}

}  // namespace encircle::dds
