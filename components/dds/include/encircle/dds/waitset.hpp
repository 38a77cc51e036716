#pragma once
/// @file
/// WaitSet and guard condition owners, for executors that wait on many readers at once.
#include <dds/dds.h>

#include <vector>

#include "encircle/core/time.hpp"
#include "encircle/dds/entity.hpp"
#include "encircle/dds/participant.hpp"

namespace encircle::dds {

/// Cyclone's wall clock (dds_time(), ns since the UNIX epoch): the clock of WaitSet::wait_until
/// and of the source timestamps Cyclone stamps.
Time cyclone_now();

/// A guard condition: set() wakes every waitset it is attached to.
class GuardCondition {
 public:
  explicit GuardCondition(Participant& p);
  void set(bool triggered = true);
  dds_entity_t handle() const { return e_.get(); }

 private:
  Entity e_;
};

/// Owns a waitset; attach conditions/entities with a token, wait() returns the triggered tokens.
class WaitSet {
 public:
  explicit WaitSet(Participant& p);
  void attach(dds_entity_t e, dds_attach_t token);
  void detach(dds_entity_t e);
  /// Waits up to `timeout` (negative = forever); returns the tokens of triggered entries.
  std::vector<dds_attach_t> wait(Duration timeout);
  /// Waits until an absolute Cyclone wall-clock time (dds_time()).
  std::vector<dds_attach_t> wait_until(dds_time_t abs);
  /// Wakes a thread blocked in wait() (the waitset triggers itself).
  void wake();

 private:
  Entity ws_;
};

}  // namespace encircle::dds
