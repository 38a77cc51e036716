#pragma once
/// @file
/// Reader<T>: a typed reader; take()/read() return loaned samples that are given back to Cyclone
/// when the LoanedSamples object goes out of scope.
#include <cstdint>

#include "encircle/dds/endpoint.hpp"
#include "encircle/dds/error.hpp"  // DdsError, what take() and read() throw
#include "encircle/dds/loan.hpp"
#include "encircle/dds/type_support.hpp"

namespace encircle::dds {

/// Samples loaned from a reader (a typed view over a Loan); the loan is returned in the
/// destructor. Iterates valid samples.
template <DdsType T>
class LoanedSamples {
 public:
  static constexpr std::uint32_t kMax = Loan::kMaxSamples;

  struct Item {
    const T& data;
    SampleInfo info;
  };
  class iterator {
   public:
    iterator(const Loan* l, std::int32_t i) : l_(l), i_(i) { skip(); }
    Item operator*() const { return Item{*static_cast<const T*>(l_->sample(i_)), l_->info(i_)}; }
    iterator& operator++() {
      ++i_;
      skip();
      return *this;
    }
    bool operator!=(const iterator& o) const { return i_ != o.i_; }

   private:
    void skip() {
      while (i_ < l_->raw_count() && !l_->valid(i_)) ++i_;
    }
    const Loan* l_;
    std::int32_t i_;
  };

  LoanedSamples(const ReaderCore& reader, Loan::Mode mode, std::uint32_t max)
      : loan_(reader, mode, max) {}

  iterator begin() const { return iterator(&loan_, 0); }
  iterator end() const { return iterator(&loan_, loan_.raw_count()); }
  /// Number of samples taken, including invalid-data notifications.
  std::int32_t raw_count() const { return loan_.raw_count(); }
  /// Number of samples with valid data.
  std::int32_t size() const { return loan_.valid_count(); }
  bool empty() const { return size() == 0; }

 private:
  Loan loan_;
};

/// Typed reader on one topic.
template <DdsType T>
class Reader : public ReaderCore {
 public:
  Reader(Participant& p, std::string topic, const QosProfile& qos)
      : ReaderCore(p, TypeSupport<T>::descriptor(), std::move(topic), qos) {}
  /// Removes up to max samples from the reader cache (loaned).
  LoanedSamples<T> take(std::uint32_t max = LoanedSamples<T>::kMax) {
    return LoanedSamples<T>(*this, Loan::Mode::kTake, max);
  }
  /// Reads up to max samples, leaving them in the cache (loaned).
  LoanedSamples<T> read(std::uint32_t max = LoanedSamples<T>::kMax) {
    return LoanedSamples<T>(*this, Loan::Mode::kRead, max);
  }
};

}  // namespace encircle::dds
