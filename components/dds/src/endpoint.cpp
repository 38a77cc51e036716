#include "encircle/dds/endpoint.hpp"

#include <thread>
#include <vector>

#include "encircle/dds/error.hpp"

namespace encircle::dds {
namespace {

Entity make_topic(Participant& p, const dds_topic_descriptor_t* desc, const std::string& name) {
  const dds_entity_t t = dds_create_topic(p.handle(), desc, name.c_str(), nullptr, nullptr);
  check(t, "dds_create_topic", name + " [" + desc->m_typename + "]");
  return Entity(t);
}

// Polls a predicate every millisecond up to the timeout (status waits are rare and short).
template <class F>
bool poll_until(Duration timeout, F&& done) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

void set_user_data(const Qos& q, std::string_view user_data) {
  if (!user_data.empty()) dds_qset_userdata(q.get(), user_data.data(), user_data.size());
}

// Counts the matched remote endpoints whose USER_DATA begins with `prefix`. `list` is
// dds_get_matched_subscriptions or _publications, `data` the matching *_data call. An endpoint
// that unmatches between the two calls is skipped (its data is null).
template <class List, class Data>
int count_matched_with_user_data(dds_entity_t e, std::string_view prefix, const std::string& topic,
                                 List list, Data data) {
  std::vector<dds_instance_handle_t> handles(8);
  for (;;) {
    const dds_return_t n = list(e, handles.data(), handles.size());
    check(n, "dds_get_matched_endpoints", topic);
    if (static_cast<std::size_t>(n) <= handles.size()) {
      handles.resize(static_cast<std::size_t>(n));
      break;
    }
    handles.resize(static_cast<std::size_t>(n));
  }
  int count = 0;
  for (const dds_instance_handle_t ih : handles) {
    dds_builtintopic_endpoint_t* ep = data(e, ih);
    if (ep == nullptr) continue;
    void* value = nullptr;
    size_t size = 0;
    if (ep->qos != nullptr && dds_qget_userdata(ep->qos, &value, &size) && value != nullptr) {
      const std::string_view ud(static_cast<const char*>(value), size);
      if (ud.substr(0, prefix.size()) == prefix) ++count;
      dds_free(value);
    }
    dds_builtintopic_free_endpoint(ep);
  }
  return count;
}

}  // namespace

WriterCore::WriterCore(Participant& p, const dds_topic_descriptor_t* desc, std::string topic,
                       const QosProfile& qos, std::string_view user_data)
    : topic_name_(std::move(topic)), qos_(qos), topic_(make_topic(p, desc, topic_name_)) {
  Qos q(qos);
  set_user_data(q, user_data);
  const dds_entity_t w = dds_create_writer(p.handle(), topic_.get(), q.get(), nullptr);
  check(w, "dds_create_writer", topic_name_);
  writer_ = Entity(w);
}

void WriterCore::write_raw(const void* sample) {
  check(dds_write(writer_.get(), sample), "dds_write", topic_name_);
  ++written_;
}

void WriterCore::write_raw(const void* sample, Time ts) {
  check(dds_write_ts(writer_.get(), sample, ts.ns), "dds_write_ts", topic_name_);
  ++written_;
}

bool WriterCore::wait_for_readers(int n, Duration timeout) const {
  return poll_until(timeout, [&] { return matched().current_count >= n; });
}

int WriterCore::matched_with_user_data(std::string_view prefix) const {
  return count_matched_with_user_data(writer_.get(), prefix, topic_name_,
                                      dds_get_matched_subscriptions,
                                      dds_get_matched_subscription_data);
}

bool WriterCore::wait_for_acks(Duration timeout) const {
  const dds_return_t rc = dds_wait_for_acks(writer_.get(), timeout.count());
  if (rc == DDS_RETCODE_TIMEOUT) return false;
  check(rc, "dds_wait_for_acks", topic_name_);
  return true;
}

ReaderCore::ReaderCore(Participant& p, const dds_topic_descriptor_t* desc, std::string topic,
                       const QosProfile& qos, std::string_view user_data)
    : topic_name_(std::move(topic)), qos_(qos), topic_(make_topic(p, desc, topic_name_)) {
  Qos q(qos);
  set_user_data(q, user_data);
  const dds_entity_t r = dds_create_reader(p.handle(), topic_.get(), q.get(), nullptr);
  check(r, "dds_create_reader", topic_name_);
  reader_ = Entity(r);
  const dds_entity_t c = dds_create_readcondition(r, DDS_ANY_STATE);
  check(c, "dds_create_readcondition", topic_name_);
  condition_ = Entity(c);
  const dds_entity_t ws = dds_create_waitset(p.handle());
  check(ws, "dds_create_waitset", topic_name_);
  waitset_ = Entity(ws);
  check(dds_waitset_attach(ws, c, 0), "dds_waitset_attach", topic_name_);
}

bool ReaderCore::wait_for_writers(int n, Duration timeout) const {
  return poll_until(timeout, [&] { return matched().current_count >= n; });
}

int ReaderCore::matched_with_user_data(std::string_view prefix) const {
  return count_matched_with_user_data(reader_.get(), prefix, topic_name_,
                                      dds_get_matched_publications,
                                      dds_get_matched_publication_data);
}

bool ReaderCore::wait_for_data(Duration timeout) const {
  dds_attach_t x;
  const dds_return_t rc = dds_waitset_wait(waitset_.get(), &x, 1, timeout.count());
  check(rc, "dds_waitset_wait", topic_name_);
  return rc > 0;
}

}  // namespace encircle::dds
