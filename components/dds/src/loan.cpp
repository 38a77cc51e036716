#include "encircle/dds/loan.hpp"

#include "encircle/dds/error.hpp"

namespace encircle::dds {

Loan::Loan(const ReaderCore& reader, Mode mode, std::uint32_t max)
    : reader_(reader.handle()), max_(max < kMaxSamples ? max : kMaxSamples) {
  const bool take = mode == Mode::kTake;
  n_ = take ? dds_take(reader_, buf_.data(), info_.data(), max_, max_)
            : dds_read(reader_, buf_.data(), info_.data(), max_, max_);
  check(n_, take ? "dds_take" : "dds_read", reader.topic());
}

Loan::~Loan() {
  if (n_ > 0) dds_return_loan(reader_, buf_.data(), n_);
}

std::int32_t Loan::valid_count() const {
  std::int32_t c = 0;
  for (std::int32_t i = 0; i < n_; ++i) c += valid(i) ? 1 : 0;
  return c;
}

SampleInfo Loan::info(std::int32_t i) const {
  const auto& si = info_[static_cast<std::size_t>(i)];
  return SampleInfo{Time{si.source_timestamp}, si.publication_handle, si.valid_data};
}

}  // namespace encircle::dds
