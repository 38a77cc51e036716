#include "encircle/dds/waitset.hpp"

#include <array>

#include "encircle/dds/error.hpp"

namespace encircle::dds {

Time cyclone_now() {
  return Time{dds_time()};
}

GuardCondition::GuardCondition(Participant& p) {
  const dds_entity_t g = dds_create_guardcondition(p.handle());
  check(g, "dds_create_guardcondition", "participant");
  e_ = Entity(g);
}

void GuardCondition::set(bool triggered) {
  check(dds_set_guardcondition(e_.get(), triggered), "dds_set_guardcondition", "guard");
}

WaitSet::WaitSet(Participant& p) {
  const dds_entity_t ws = dds_create_waitset(p.handle());
  check(ws, "dds_create_waitset", "participant");
  ws_ = Entity(ws);
  // The waitset attached to itself: wake() triggers it.
  check(dds_waitset_attach(ws, ws, static_cast<dds_attach_t>(-1)), "dds_waitset_attach", "self");
}

void WaitSet::attach(dds_entity_t e, dds_attach_t token) {
  check(dds_waitset_attach(ws_.get(), e, token), "dds_waitset_attach",
        "entity " + std::to_string(e));
}

void WaitSet::detach(dds_entity_t e) {
  check(dds_waitset_detach(ws_.get(), e), "dds_waitset_detach", "entity " + std::to_string(e));
}

namespace {
std::vector<dds_attach_t> collect(dds_entity_t ws, dds_return_t n,
                                  const std::array<dds_attach_t, 256>& xs) {
  check(n, "dds_waitset_wait", "waitset");
  std::vector<dds_attach_t> out;
  const int m = n < static_cast<int>(xs.size()) ? n : static_cast<int>(xs.size());
  for (int i = 0; i < m; ++i) {
    if (xs[i] == static_cast<dds_attach_t>(-1)) {
      dds_waitset_set_trigger(ws, false);
      continue;
    }
    out.push_back(xs[i]);
  }
  return out;
}
}  // namespace

std::vector<dds_attach_t> WaitSet::wait(Duration timeout) {
  std::array<dds_attach_t, 256> xs{};
  const dds_duration_t t = timeout.count() < 0 ? DDS_INFINITY : timeout.count();
  return collect(ws_.get(), dds_waitset_wait(ws_.get(), xs.data(), xs.size(), t), xs);
}

std::vector<dds_attach_t> WaitSet::wait_until(dds_time_t abs) {
  std::array<dds_attach_t, 256> xs{};
  return collect(ws_.get(), dds_waitset_wait_until(ws_.get(), xs.data(), xs.size(), abs), xs);
}

void WaitSet::wake() {
  check(dds_waitset_set_trigger(ws_.get(), true), "dds_waitset_set_trigger", "waitset");
}

}  // namespace encircle::dds
