#pragma once
/// @file
/// Reader<T>: a typed reader; take()/read() return loaned samples that are given back to Cyclone
/// when the LoanedSamples object goes out of scope.
#include <array>
#include <cstdint>
#include <vector>

#include "encircle/dds/endpoint.hpp"
#include "encircle/dds/error.hpp"
#include "encircle/dds/type_support.hpp"

namespace encircle::dds {

/// What DDS says about a sample besides its data.
struct SampleInfo {
  Time source_timestamp;                       ///< writer's timestamp (sim time in lockstep runs)
  dds_instance_handle_t publication_handle;    ///< identifies the writer (per reader)
  bool valid_data;                             ///< false for dispose/unregister notifications
};

/// Samples loaned from a reader; the loan is returned in the destructor. Iterates valid samples.
template <DdsType T>
class LoanedSamples {
 public:
  static constexpr std::uint32_t kMax = 64;

  struct Item {
    const T& data;
    SampleInfo info;
  };
  class iterator {
   public:
    iterator(const LoanedSamples* s, std::int32_t i) : s_(s), i_(i) { skip(); }
    Item operator*() const {
      const auto& si = s_->info_[i_];
      return Item{*static_cast<const T*>(s_->buf_[i_]),
                  SampleInfo{Time{si.source_timestamp}, si.publication_handle, si.valid_data}};
    }
    iterator& operator++() {
      ++i_;
      skip();
      return *this;
    }
    bool operator!=(const iterator& o) const { return i_ != o.i_; }

   private:
    void skip() {
      while (i_ < s_->n_ && !s_->info_[i_].valid_data) ++i_;
    }
    const LoanedSamples* s_;
    std::int32_t i_;
  };

  LoanedSamples(dds_entity_t reader, bool take, std::uint32_t max) : reader_(reader) {
    buf_.fill(nullptr);
    const std::uint32_t m = max < kMax ? max : kMax;
    n_ = take ? dds_take(reader, buf_.data(), info_.data(), m, m)
              : dds_read(reader, buf_.data(), info_.data(), m, m);
    check(n_, take ? "dds_take" : "dds_read", topic_name_of(reader));
  }
  LoanedSamples(const LoanedSamples&) = delete;
  LoanedSamples& operator=(const LoanedSamples&) = delete;
  ~LoanedSamples() {
    if (n_ > 0) dds_return_loan(reader_, buf_.data(), n_);
  }

  iterator begin() const { return iterator(this, 0); }
  iterator end() const { return iterator(this, n_); }
  /// Number of samples taken, including invalid-data notifications.
  std::int32_t raw_count() const { return n_; }
  /// Number of samples with valid data.
  std::int32_t size() const {
    std::int32_t c = 0;
    for (std::int32_t i = 0; i < n_; ++i) c += info_[i].valid_data ? 1 : 0;
    return c;
  }
  bool empty() const { return size() == 0; }

 private:
  dds_entity_t reader_;
  std::array<void*, kMax> buf_;
  std::array<dds_sample_info_t, kMax> info_;
  std::int32_t n_ = 0;
};

/// Typed reader on one topic.
template <DdsType T>
class Reader : public ReaderCore {
 public:
  Reader(Participant& p, std::string topic, const QosProfile& qos)
      : ReaderCore(p, TypeSupport<T>::descriptor(), std::move(topic), qos) {}
  /// Removes up to max samples from the reader cache (loaned).
  LoanedSamples<T> take(std::uint32_t max = LoanedSamples<T>::kMax) {
    return LoanedSamples<T>(handle(), true, max);
  }
  /// Reads up to max samples, leaving them in the cache (loaned).
  LoanedSamples<T> read(std::uint32_t max = LoanedSamples<T>::kMax) {
    return LoanedSamples<T>(handle(), false, max);
  }
};

}  // namespace encircle::dds
