#include "encircle/dds/owned_sample.hpp"

#include <cstring>
#include <utility>

#include "encircle/dds/serialized.hpp"

namespace encircle::dds {

OwnedSample::OwnedSample(const dds_topic_descriptor_t* desc)
    : desc_(desc), sample_(dds_alloc(desc->m_size)) {
  std::memset(sample_, 0, desc->m_size);
}

OwnedSample::OwnedSample(const dds_topic_descriptor_t* desc, const void* sample)
    : OwnedSample(desc) {
  // Through CDR: Cyclone's C API has no deep copy of a sample; serialize + deserialize is one
  // (and what a second process would receive). The delegated constructor has run, so the
  // destructor frees the sample if this throws.
  deserialize(desc, serialize(desc, sample), sample_);
}

OwnedSample OwnedSample::from_cdr(const dds_topic_descriptor_t* desc,
                                  std::span<const std::uint8_t> bytes) {
  OwnedSample s(desc);
  deserialize(desc, bytes, s.get());
  return s;
}

OwnedSample::OwnedSample(OwnedSample&& o) noexcept
    : desc_(o.desc_), sample_(std::exchange(o.sample_, nullptr)) {}

OwnedSample& OwnedSample::operator=(OwnedSample&& o) noexcept {
  if (this != &o) {
    reset();
    desc_ = o.desc_;
    sample_ = std::exchange(o.sample_, nullptr);
  }
  return *this;
}

OwnedSample::~OwnedSample() {
  reset();
}

void OwnedSample::reset() {
  if (sample_) dds_sample_free(sample_, desc_, DDS_FREE_ALL);
  sample_ = nullptr;
}

}  // namespace encircle::dds
