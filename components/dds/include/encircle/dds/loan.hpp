#pragma once
/// @file
/// Untyped access to a reader's samples for code that handles every topic type alike (the
/// runtime's executor): Loan owns samples on loan from Cyclone and gives them back in its
/// destructor; OwnedSample (owned_sample.hpp) deep-copies one that must outlive the loan. The typed
/// LoanedSamples<T> of Reader<T> is a view over a Loan.
#include <dds/dds.h>

#include <array>
#include <cstdint>
#include <span>

#include "encircle/core/time.hpp"
#include "encircle/dds/endpoint.hpp"
#include "encircle/dds/owned_sample.hpp"

namespace encircle::dds {

/// What DDS says about a sample besides its data.
struct SampleInfo {
  Time source_timestamp;                     ///< writer's timestamp (sim time in lockstep runs)
  dds_instance_handle_t publication_handle;  ///< identifies the writer (per reader)
  bool valid_data;                           ///< false for dispose/unregister notifications
};

/// Up to kMaxSamples samples taken (or read) from a reader in one call, on loan from Cyclone.
/// Not copyable or movable: the sample pointers live in the object itself.
class Loan {
 public:
  /// Samples per call. The loan's pointer and info arrays live in this object (on the caller's
  /// stack), so the bound is a fixed array size; callers loop while full() to drain a reader.
  static constexpr std::uint32_t kMaxSamples = 64;
  enum class Mode { kTake, kRead };

  /// Takes (removes from the reader cache) or reads up to max samples; throws DdsError naming the
  /// call and the topic.
  explicit Loan(const ReaderCore& reader, Mode mode = Mode::kTake, std::uint32_t max = kMaxSamples);
  Loan(const Loan&) = delete;
  Loan& operator=(const Loan&) = delete;
  ~Loan();

  /// Samples on loan, including invalid-data notifications (dispose, unregister).
  std::int32_t raw_count() const { return n_; }
  /// Samples with valid data.
  std::int32_t valid_count() const;
  /// True when the call returned as many samples as it asked for: more may be waiting.
  bool full() const { return n_ == static_cast<std::int32_t>(max_); }
  bool valid(std::int32_t i) const { return info_[static_cast<std::size_t>(i)].valid_data; }
  /// The i-th sample (its type is the reader's); valid only while the loan lives.
  const void* sample(std::int32_t i) const { return buf_[static_cast<std::size_t>(i)]; }
  SampleInfo info(std::int32_t i) const;

 private:
  dds_entity_t reader_;
  std::uint32_t max_;
  std::array<void*, kMaxSamples> buf_{};
  std::array<dds_sample_info_t, kMaxSamples> info_{};
  std::int32_t n_ = 0;
};

}  // namespace encircle::dds
