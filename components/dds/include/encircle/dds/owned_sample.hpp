#pragma once
/// @file
/// OwnedSample: an idlc C sample of a type chosen at run time, owned — what bridges and generic
/// tools deserialize into and write, and what the runtime keeps of a loaned sample that must
/// outlive its Loan (loan.hpp).
#include <dds/dds.h>

#include <cstdint>
#include <span>

namespace encircle::dds {

/// An idlc C sample of a type given by its descriptor, owned: freed with the descriptor, strings
/// and sequences included. Movable, not copyable; a default-constructed or moved-from one is empty.
class OwnedSample {
 public:
  OwnedSample() = default;
  /// A zero-initialised sample of the descriptor's type.
  explicit OwnedSample(const dds_topic_descriptor_t* desc);
  /// A deep copy of `sample`, a sample of the descriptor's type, every string and sequence
  /// included.
  OwnedSample(const dds_topic_descriptor_t* desc, const void* sample);
  OwnedSample(const OwnedSample&) = delete;
  OwnedSample& operator=(const OwnedSample&) = delete;
  OwnedSample(OwnedSample&& o) noexcept;
  OwnedSample& operator=(OwnedSample&& o) noexcept;
  ~OwnedSample();

  /// A sample holding the CDR bytes; throws std::invalid_argument when they are not a valid sample.
  static OwnedSample from_cdr(const dds_topic_descriptor_t* desc,
                              std::span<const std::uint8_t> bytes);

  void* get() { return sample_; }
  const void* get() const { return sample_; }
  const dds_topic_descriptor_t* descriptor() const { return desc_; }
  explicit operator bool() const { return sample_ != nullptr; }

 private:
  void reset();
  const dds_topic_descriptor_t* desc_ = nullptr;
  void* sample_ = nullptr;
};

}  // namespace encircle::dds
