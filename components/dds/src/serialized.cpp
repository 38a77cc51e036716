#include "encircle/dds/serialized.hpp"

#include <dds/ddsi/ddsi_cdrstream.h>
#include <dds/ddsi/ddsi_serdata.h>

#include <array>
#include <cstring>
#include <stdexcept>

#include "encircle/dds/error.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/owned_sample.hpp"

namespace encircle::dds {
namespace {

constexpr std::uint32_t kXcdr1 = 1;  // CDR_ENC_VERSION_1 (q_protocol.h)

const dds_topic_descriptor_t* require_type(const std::string& type_name, const std::string& topic) {
  const auto* d = descriptor_by_type_name(type_name);
  if (!d) throw std::invalid_argument(topic + ": unknown DDS type '" + type_name + "'");
  return d;
}

bool host_is_little_endian() {
  const std::uint16_t one = 1;
  std::uint8_t b;
  std::memcpy(&b, &one, 1);
  return b == 1;
}

}  // namespace

std::vector<std::uint8_t> serialize(const dds_topic_descriptor_t* desc, const void* sample) {
  dds_ostream_t os;
  dds_ostream_init(&os, 0, kXcdr1);
  dds_stream_write(&os, static_cast<const char*>(sample), desc->m_ops);
  const std::uint32_t pad = (4 - os.m_index % 4) % 4;
  std::vector<std::uint8_t> out(4 + os.m_index + pad, 0);
  out[0] = 0x00;
  out[1] = host_is_little_endian() ? 0x01 : 0x00;  // CDR_LE / CDR_BE
  out[3] = static_cast<std::uint8_t>(pad);          // options: padding bytes at the end
  if (os.m_index) std::memcpy(out.data() + 4, os.m_buffer, os.m_index);
  dds_ostream_fini(&os);
  return out;
}

void deserialize(const dds_topic_descriptor_t* desc, std::span<const std::uint8_t> bytes, void* sample) {
  const std::string what = std::string(desc->m_typename);
  if (bytes.size() < 4) throw std::invalid_argument(what + ": serialized sample shorter than its 4-byte header");
  if (bytes[0] != 0x00 || (bytes[1] != 0x00 && bytes[1] != 0x01)) {
    throw std::invalid_argument(what + ": unsupported encapsulation 0x" +
                                std::to_string(bytes[0]) + "/" + std::to_string(bytes[1]) +
                                " (expected plain CDR, XCDR1)");
  }
  const bool data_le = bytes[1] == 0x01;
  std::vector<char> data(bytes.begin() + 4, bytes.end());
  std::uint32_t off = 0;
  if (!dds_stream_normalize_data(data.data(), &off, static_cast<std::uint32_t>(data.size()),
                                 data_le != host_is_little_endian(), kXcdr1, desc->m_ops)) {
    throw std::invalid_argument(what + ": serialized sample is truncated or malformed (" +
                                std::to_string(bytes.size()) + " bytes)");
  }
  dds_istream_t is;
  dds_istream_init(&is, static_cast<std::uint32_t>(data.size()), data.data(), kXcdr1);
  dds_stream_read(&is, static_cast<char*>(sample), desc->m_ops);
  dds_istream_fini(&is);
}

SerializedReader::SerializedReader(Participant& p, const std::string& topic, const std::string& type_name,
                                   const QosProfile& qos)
    : core_(p, require_type(type_name, topic), topic, qos) {}

std::vector<SerializedSample> SerializedReader::take(std::uint32_t max) {
  std::array<ddsi_serdata*, 64> buf{};
  std::array<dds_sample_info_t, 64> info{};
  const std::uint32_t m = max < buf.size() ? max : static_cast<std::uint32_t>(buf.size());
  const dds_return_t n = dds_takecdr(core_.handle(), buf.data(), m, info.data(), DDS_ANY_STATE);
  check(n, "dds_takecdr", core_.topic());
  std::vector<SerializedSample> out;
  const Time now{dds_time()};
  for (dds_return_t i = 0; i < n; ++i) {
    if (info[i].valid_data) {
      SerializedSample s;
      const std::uint32_t size = ddsi_serdata_size(buf[i]);
      s.bytes.resize(size);
      ddsi_serdata_to_ser(buf[i], 0, size, s.bytes.data());
      s.source_timestamp = Time{info[i].source_timestamp};
      s.reception_time = now;
      out.push_back(std::move(s));
    }
    ddsi_serdata_unref(buf[i]);
  }
  return out;
}

SerializedWriter::SerializedWriter(Participant& p, const std::string& topic, const std::string& type_name,
                                   const QosProfile& qos)
    : desc_(require_type(type_name, topic)), core_(p, desc_, topic, qos) {}

void SerializedWriter::write(std::span<const std::uint8_t> bytes, std::optional<Time> ts) {
  OwnedSample sample(desc_);
  try {
    deserialize(desc_, bytes, sample.get());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(core_.topic() + ": " + e.what());
  }
  if (ts) core_.write_raw(sample.get(), *ts);
  else core_.write_raw(sample.get());
}

}  // namespace encircle::dds
