// Fuzz bytes -> a generated C sample, decoded by Cyclone DDS's own CDR stream code, as the service's readers do
// with a received sample: the 4-byte encapsulation header, refused unless it is plain CDR (XCDR1, either byte
// order) as the service's topics refuse it (objrec/dds/xcdr1_guard.hpp: Cyclone 0.10.2 writes past the buffer
// normalising some XCDR2 input), then dds_stream_normalize (which checks every length and bound against the
// buffer, so a lying sequence length is refused there), then dds_stream_read_sample on the generated type's ops
// (idl/, objrec_idl). Only DDS harnesses include this.
#pragma once

#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>
#include <dds/ddsi/ddsi_serdata_default.h>
#include <dds/ddsi/q_protocol.h>  // CDR_ENC_VERSION_1

#include "objrec/dds/xcdr1_guard.hpp"

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace objrec::fuzz {

/// A decoded sample of type T (owned; freed with dds_sample_free), or none when Cyclone refuses the bytes.
template <class T>
class CdrSample {
 public:
  CdrSample(const dds_topic_descriptor_t& desc, const std::uint8_t* data, std::size_t size) : desc_(desc) {
    if (size < 4 || size > UINT32_MAX) return;
    // Encapsulation identifier (big-endian on the wire): 0/1 = CDR BE/LE; anything else the service drops.
    if (!objrec::dds::isXcdr1Encapsulation(data)) return;
    const std::uint32_t xcdr = CDR_ENC_VERSION_1;
    const bool little = data[1] == 1;
    // The payload in 8-byte aligned memory, as in Cyclone's receive buffers (CDR alignment is relative to it),
    // followed by guard bytes: Cyclone is not instrumented, so a write of its past the payload would corrupt the
    // heap unseen by ASan (seen as an ASan bad free on an empty input, long after the write).
    const std::uint32_t n = std::uint32_t(size - 4);
    buffer_.assign(n / 8 + 1 + kGuardWords, kGuard);
    std::memcpy(buffer_.data(), data + 4, n);
    const auto guards_intact = [&] {
      const auto* bytes = reinterpret_cast<const std::uint8_t*>(buffer_.data());
      for (std::size_t i = n; i < buffer_.size() * 8; ++i)
        if (bytes[i] != std::uint8_t(kGuard)) return false;
      return true;
    };
    // The sertype a topic of `desc` gets, reduced to what the stream code reads: the ops and the flags.
    ddsi_sertype_default st{};
    st.type.size = desc.m_size;
    st.type.align = desc.m_align;
    st.type.flagset = desc.m_flagset;
    st.type.ops.nops = desc.m_nops;
    st.type.ops.ops = const_cast<std::uint32_t*>(desc.m_ops);
    std::uint32_t actual = 0;
    const bool bswap = little != (DDSRT_ENDIAN == DDSRT_LITTLE_ENDIAN);
    const bool normalized = dds_stream_normalize(buffer_.data(), n, bswap, xcdr, &st, false, &actual);
    if (!guards_intact()) {
      std::fprintf(stderr, "fuzz invariant failed: dds_stream_normalize wrote past the %u-byte payload\n", unsigned(n));
      std::abort();
    }
    if (!normalized) return;
    dds_istream_t is;
    dds_istream_init(&is, actual, buffer_.data(), xcdr);
    sample_ = static_cast<T*>(dds_alloc(desc.m_size));
    dds_stream_read_sample(&is, sample_, &st);
    if (!guards_intact()) {
      std::fprintf(stderr, "fuzz invariant failed: dds_stream_read_sample wrote past the %u-byte payload\n", unsigned(n));
      std::abort();
    }
  }
  ~CdrSample() {
    if (sample_) dds_sample_free(sample_, &desc_, DDS_FREE_ALL);
  }
  CdrSample(const CdrSample&) = delete;
  CdrSample& operator=(const CdrSample&) = delete;

  /// The decoded sample, or nullptr when Cyclone refused the bytes.
  const T* get() const { return sample_; }

 private:
  static constexpr std::size_t kGuardWords = 64;
  static constexpr std::uint64_t kGuard = 0xa5a5a5a5a5a5a5a5ull;
  const dds_topic_descriptor_t& desc_;
  std::vector<std::uint64_t> buffer_;
  T* sample_ = nullptr;
};

/// `sample` serialised with Cyclone's writer code (little-endian CDR, with its encapsulation header): seeds.
inline std::vector<std::uint8_t> serialize(const dds_topic_descriptor_t& desc, const void* sample) {
  ddsi_sertype_default st{};
  st.type.size = desc.m_size;
  st.type.align = desc.m_align;
  st.type.flagset = desc.m_flagset;
  st.type.ops.nops = desc.m_nops;
  st.type.ops.ops = const_cast<std::uint32_t*>(desc.m_ops);
  dds_ostreamLE_t os;
  dds_ostreamLE_init(&os, 0, CDR_ENC_VERSION_1);
  std::vector<std::uint8_t> out = {0x00, 0x01, 0x00, 0x00};
  if (dds_stream_write_sampleLE(&os, sample, &st))
    out.insert(out.end(), os.x.m_buffer, os.x.m_buffer + os.x.m_index);
  dds_ostreamLE_fini(&os);
  return out;
}

}  // namespace objrec::fuzz
