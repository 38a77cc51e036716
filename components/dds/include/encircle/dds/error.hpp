#pragma once
/// @file
/// The one place where Cyclone return codes become exceptions: every dds_* call in the layer goes
/// through check(), which names the call and the entity ("dds_create_writer(rt/r1/pose): ...").
#include <dds/dds.h>

#include <stdexcept>
#include <string>
#include <string_view>

namespace encircle::dds {

/// A failed Cyclone call: what() names the call, the entity and Cyclone's reason.
class DdsError : public std::runtime_error {
 public:
  DdsError(std::string call, std::string entity, dds_return_t rc);
  const std::string& call() const { return call_; }
  const std::string& entity() const { return entity_; }
  dds_return_t code() const { return rc_; }

 private:
  std::string call_;
  std::string entity_;
  dds_return_t rc_;
};

/// Throws DdsError when rc < 0; returns rc otherwise (entity handles are positive).
inline dds_return_t check(dds_return_t rc, std::string_view call, std::string_view entity) {
  if (rc < 0) throw DdsError(std::string(call), std::string(entity), rc);
  return rc;
}

/// Cyclone's text for a return code ("Timeout", "Precondition not met", ...).
std::string retcode_text(dds_return_t rc);

}  // namespace encircle::dds
