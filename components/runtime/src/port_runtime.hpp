#pragma once
// Internal: the runtime state of one declared port (its DDS endpoint, callbacks, and the samples
// held back in lockstep runs until their simulation time has passed).
#include <memory>
#include <vector>

#include "encircle/dds/endpoint.hpp"
#include "encircle/runtime/component.hpp"
#include "encircle/runtime/lockstep.hpp"

namespace encircle::runtime {

struct PortRuntime {
  PortDecl decl;
  std::string topic;
  dds::QosProfile declared_qos;  ///< the profile as configured (depth used for lockstep delivery)
  dds::QosProfile wire_qos;      ///< what the endpoint was created with
  std::unique_ptr<dds::WriterCore> writer;
  std::unique_ptr<dds::ReaderCore> reader;
  std::vector<UntypedCallback> callbacks;
  std::vector<Delivery> deliveries;  ///< per callback: what it may do (Context::subscribe)
  lockstep::HeldSamples held;        ///< lockstep: taken, not yet visible
  std::uint64_t received = 0;
  std::uint64_t delivered = 0;
  // Age of the samples delivered (this host's clock at delivery - the writer's source timestamp;
  // simulation time in lockstep runs), for RUN_DIR/ports/<host>.json.
  double age_sum_s = 0;
  double age_max_s = 0;
};

}  // namespace encircle::runtime
