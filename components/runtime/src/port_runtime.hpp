#pragma once
// Internal: the runtime state of one declared port (its DDS endpoint, callbacks, and the samples
// held back in lockstep runs until their simulation time has passed).
#include <deque>
#include <memory>
#include <vector>

#include "encircle/dds/endpoint.hpp"
#include "encircle/runtime/component.hpp"

namespace encircle::runtime {

/// A deep copy of a sample (owned, freed with the descriptor) held until it becomes visible.
struct HeldSample {
  const dds_topic_descriptor_t* desc = nullptr;
  void* sample = nullptr;
  SampleMeta meta;
  HeldSample() = default;
  HeldSample(const HeldSample&) = delete;
  HeldSample& operator=(const HeldSample&) = delete;
  HeldSample(HeldSample&& o) noexcept : desc(o.desc), sample(std::exchange(o.sample, nullptr)), meta(o.meta) {}
  HeldSample& operator=(HeldSample&& o) noexcept {
    if (this != &o) {
      free_sample();
      desc = o.desc;
      sample = std::exchange(o.sample, nullptr);
      meta = o.meta;
    }
    return *this;
  }
  ~HeldSample() { free_sample(); }
  void free_sample() {
    if (sample) dds_sample_free(sample, desc, DDS_FREE_ALL);
    sample = nullptr;
  }
};

struct PortRuntime {
  PortDecl decl;
  std::string topic;
  dds::QosProfile declared_qos;  ///< the profile as configured (depth used for lockstep delivery)
  dds::QosProfile wire_qos;      ///< what the endpoint was created with
  std::unique_ptr<dds::WriterCore> writer;
  std::unique_ptr<dds::ReaderCore> reader;
  std::vector<UntypedCallback> callbacks;
  std::deque<HeldSample> held;
  std::uint64_t received = 0;
  std::uint64_t delivered = 0;
  std::uint64_t dropped_history = 0;  ///< superseded before delivery (keep_last depth)
};

}  // namespace encircle::runtime
