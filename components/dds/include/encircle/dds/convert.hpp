#pragma once
/// @file
/// Helpers for the component edge: owning samples, strings, sequences and time, so domain code
/// never juggles char*, _buffer, _length or _release.
#include <dds/dds.h>

#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

#include "encircle/core/time.hpp"
#include "encircle/dds/msg.hpp"

namespace encircle::dds {

/// Owns one sample of an idlc type: zero-initialised, contents freed by Cyclone's own rules
/// (strings always; sequence buffers when _release is true).
template <DdsType T>
class Sample {
 public:
  Sample() { std::memset(&v_, 0, sizeof v_); }
  ~Sample() { dds_sample_free(&v_, TypeSupport<T>::descriptor(), DDS_FREE_CONTENTS); }
  Sample(const Sample&) = delete;
  Sample& operator=(const Sample&) = delete;
  Sample(Sample&& o) noexcept {
    std::memcpy(&v_, &o.v_, sizeof v_);
    std::memset(&o.v_, 0, sizeof o.v_);
  }
  Sample& operator=(Sample&& o) noexcept {
    if (this != &o) {
      dds_sample_free(&v_, TypeSupport<T>::descriptor(), DDS_FREE_CONTENTS);
      std::memcpy(&v_, &o.v_, sizeof v_);
      std::memset(&o.v_, 0, sizeof o.v_);
    }
    return *this;
  }
  T* operator->() { return &v_; }
  const T* operator->() const { return &v_; }
  T& operator*() { return v_; }
  const T& operator*() const { return v_; }
  T& get() { return v_; }
  const T& get() const { return v_; }

 private:
  T v_;
};

/// Replaces an owned string field with a copy of s.
inline void set_string(char*& field, std::string_view s) {
  dds_free(field);
  field = static_cast<char*>(dds_alloc(s.size() + 1));
  std::memcpy(field, s.data(), s.size());
  field[s.size()] = '\0';
}

/// A string field as a view (empty for nullptr).
inline std::string_view view(const char* s) { return s ? std::string_view(s) : std::string_view(); }

template <class Seq>
using SequenceElement = std::remove_pointer_t<decltype(Seq::_buffer)>;

/// Resizes an idlc sequence to n zero-initialised owned elements (old contents freed only if the
/// sequence owned them); returns the buffer to fill.
template <class Seq>
SequenceElement<Seq>* resize_sequence(Seq& seq, std::uint32_t n) {
  using E = SequenceElement<Seq>;
  if (seq._release) dds_free(seq._buffer);
  seq._buffer = n ? static_cast<E*>(dds_alloc(sizeof(E) * n)) : nullptr;
  if (n) std::memset(seq._buffer, 0, sizeof(E) * n);
  seq._length = seq._maximum = n;
  seq._release = true;
  return seq._buffer;
}

/// Copies a contiguous range of trivially copyable elements into an owned sequence.
template <class Seq, class E>
  requires std::is_trivially_copyable_v<E> && std::is_same_v<std::remove_cv_t<E>, SequenceElement<Seq>>
void assign_sequence(Seq& seq, std::span<E> data) {
  auto* buf = resize_sequence(seq, static_cast<std::uint32_t>(data.size()));
  if (!data.empty()) std::memcpy(buf, data.data(), sizeof(SequenceElement<Seq>) * data.size());
}

/// Points a sequence at memory owned elsewhere (zero copy for writing); the caller keeps `data`
/// alive until the write returns. The sample will not free it.
template <class Seq, class E>
void borrow_sequence(Seq& seq, std::span<E> data) {
  if (seq._release) dds_free(seq._buffer);
  seq._buffer = const_cast<SequenceElement<Seq>*>(data.data());
  seq._length = seq._maximum = static_cast<std::uint32_t>(data.size());
  seq._release = false;
}

/// A sequence's elements as a span.
template <class Seq>
std::span<const SequenceElement<Seq>> as_span(const Seq& seq) {
  return {seq._buffer, seq._buffer ? seq._length : 0u};
}

/// encircle::Time -> builtin_interfaces/Time (floor division: nanosec always in [0, 1e9)).
inline ros_msg::Time to_msg_time(Time t) {
  std::int64_t sec = t.ns / 1'000'000'000;
  std::int64_t nsec = t.ns % 1'000'000'000;
  if (nsec < 0) {
    nsec += 1'000'000'000;
    sec -= 1;
  }
  return ros_msg::Time{static_cast<std::int32_t>(sec), static_cast<std::uint32_t>(nsec)};
}
/// builtin_interfaces/Time -> encircle::Time.
inline Time from_msg_time(const ros_msg::Time& t) {
  return Time{static_cast<std::int64_t>(t.sec) * 1'000'000'000 + static_cast<std::int64_t>(t.nanosec)};
}

/// Fills an encircle::msg::Header.
inline void fill_header(msg::Header& h, Time stamp, std::uint32_t seq, std::string_view frame_id) {
  h.stamp = to_msg_time(stamp);
  h.seq = seq;
  set_string(h.frame_id, frame_id);
}
/// Fills a std_msgs/Header.
inline void fill_header(ros_msg::Header& h, Time stamp, std::string_view frame_id) {
  h.stamp = to_msg_time(stamp);
  set_string(h.frame_id, frame_id);
}

}  // namespace encircle::dds
