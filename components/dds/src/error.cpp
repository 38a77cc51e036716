#include "encircle/dds/error.hpp"

namespace encircle::dds {

std::string retcode_text(dds_return_t rc) { return dds_strretcode(rc < 0 ? -rc : rc); }

DdsError::DdsError(std::string call, std::string entity, dds_return_t rc)
    : std::runtime_error(call + "(" + entity + "): " + retcode_text(rc)),
      call_(std::move(call)),
      entity_(std::move(entity)),
      rc_(rc) {}

}  // namespace encircle::dds
