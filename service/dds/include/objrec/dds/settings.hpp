// How objrec's programs configure Cyclone DDS: one XML fragment, built here, given to dds_create_domain before
// the first participant of the domain exists.
//
// Multi-megabyte samples (docs/ros2-wire.md, measured on this kind of machine): with Cyclone's defaults a 4 MiB
// cloud had a 209 ms 90th-percentile round trip (retransmit storms); with the settings below 2.0 ms.
//   General/MaxMessageSize 65500B, General/FragmentSize 65000B   fewer, larger UDP datagrams
//   Internal/SocketReceiveBufferSize, SocketSendBufferSize        min=<socket_buffer> when the kernel allows it
//   Internal/Watermarks/WhcHigh <whc_high>                         a writer may have a whole cloud unacknowledged
//   Internal/MaxSampleSize <max_sample>                             (when set) larger samples are dropped unread
//   Internal/Defrag*MaxSamples, *ReorderMaxSamples, DeliveryQueueMaxSamples   how many samples, each up to
//                                                                  max_sample, the receive path holds at once
//   Security (when security_folder is set)                         DDS Security, see below
// Socket buffers: Linux caps SO_RCVBUF / SO_SNDBUF at net.core.rmem_max / wmem_max, and Cyclone refuses to
// create the domain when a `min=` cannot be met. So the kernel limits are read first: where one is lower than
// `socket_buffer_bytes` the buffer is requested with `max=` instead (take what the kernel gives) and a warning
// says so and how to raise the limit; should the domain still fail, it is retried once with `max=`.
//
// Network: by default Cyclone picks an interface and discovers peers by multicast. `network_interface = "lo"`
// (what the tests use) confines everything to loopback: multicast off, unicast discovery of the participants on
// 127.0.0.1 (ParticipantIndex auto).
//
// Security: `security_folder` names one identity folder made by scripts/make-security.sh (its certificate and
// key, the identity and permissions CA certificates, the signed governance and permissions, under fixed names:
// kSecurityFiles). Cyclone's authentication, access control and cryptography plugins (Debian's libddsc0debian)
// are then loaded for the domain; a missing file is an Error(Config) naming it, before Cyclone is asked.
//
// CYCLONEDDS_URI, when set, is appended after objrec's fragment, so that a user's settings override these.
#pragma once

#include "objrec/dds/dds.hpp"

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace objrec::dds {

struct DdsSettings {
  int domain_id = 0;                            ///< DDS domain, 0..232
  std::string network_interface;                ///< "" = Cyclone's choice; "lo" = loopback only; or a name / address
  std::size_t socket_buffer_bytes = 4u << 20;   ///< requested socket send and receive buffer [bytes]
  std::size_t whc_high_bytes = 16u << 20;       ///< writer history high watermark [bytes]
  int max_participants_per_host = 40;           ///< loopback mode: participant indices probed by unicast discovery
  /// Internal/MaxSampleSize [bytes]: Cyclone discards a larger sample when its first fragment arrives, before
  /// anything is allocated for it (and refuses to send one). 0 = Cyclone's default (2 GiB).
  std::size_t max_sample_bytes = 0;
  /// Internal/DefragReliableMaxSamples, DefragUnreliableMaxSamples: samples of one remote writer reassembled
  /// at once (Cyclone's defaults 16 and 4). Each may be max_sample_bytes large, so fewer bound the memory a
  /// flood of maximum-size samples can hold; a reliable writer's next sample waits for a retransmission.
  int defrag_reliable_max_samples = 4;
  int defrag_unreliable_max_samples = 2;
  /// Internal/PrimaryReorderMaxSamples and SecondaryReorderMaxSamples (Cyclone: 128 each) and
  /// DeliveryQueueMaxSamples (256): whole samples received out of order or waiting for delivery to readers.
  int reorder_max_samples = 32;
  int delivery_queue_max_samples = 64;
  /// DDS Security: an identity folder of scripts/make-security.sh (DIR/service, DIR/recognizer, DIR/enroller);
  /// "" = no security (any participant of the domain may talk to any other).
  std::string security_folder;
};

/// The files an identity folder holds (scripts/make-security.sh), in this order: identity CA, identity
/// certificate, private key, permissions CA, governance, permissions.
inline const char* const kSecurityFiles[] = {"identity_ca.pem", "cert.pem", "key.pem", "permissions_ca.pem",
                                             "governance.p7s", "permissions.p7s"};

/// The <Security> element for an identity folder. Throws Error(Config) naming a missing file or plugin.
std::string securityXml(const std::string& folder);

/// What bounds a legitimate sample, from the recogniser's input limits (the service's default cap).
struct SampleLimits {
  std::size_t max_points = 5'000'000;   ///< recognition.input.max_points
  /// A request's cloud: the widest point objrec reads (x, y, z float64 + rgb + intensity + padding) [bytes].
  std::size_t point_bytes = 32;
  /// Stereo matching at downscale d turns d^2 pixels into one point, so a legitimate pair's images may hold
  /// up to d^2 x max_points pixels each; 2 is the largest stereo.*.downscale accepts.
  std::size_t stereo_downscale = 2;
  std::size_t pixel_bytes = 4;          ///< the widest image encoding accepted (rgba8, bgra8, 32FC1) [bytes]
  std::size_t margin_bytes = 8u << 20;  ///< camera_infos, options, names, CDR framing [bytes]
};
/// Internal/MaxSampleSize for `limits`: the largest of a cloud (max_points x point_bytes), a stereo pair
/// (2 images of d^2 x max_points pixels) and a depth image with its intensity image, plus the margin.
/// The defaults give 160 MB + 8 MiB (168.6 MiB).
std::size_t maxSampleBytes(const SampleLimits& limits);

/// Kernel socket buffer limits (net.core.rmem_max / wmem_max) [bytes]; 0 when unknown.
struct KernelBufferLimits {
  std::size_t rmem_max = 0;
  std::size_t wmem_max = 0;
};
KernelBufferLimits readKernelBufferLimits();

/// The XML fragment for `settings`. `use_min` chooses min= (must have) or max= (best effort) socket buffers.
std::string cycloneConfigXml(const DdsSettings& settings, bool use_min_receive, bool use_min_send);

/// One domain of this process, created with objrec's configuration. Shared by every participant of the
/// process in that domain (Cyclone allows one configuration per domain per process).
class Domain {
 public:
  /// The process's domain `settings.domain_id`, created on first use. Warnings about the configuration (kernel
  /// limits, an existing domain created without objrec's settings) are logged once.
  /// Throws DdsError when the domain cannot be created, or Error(InvalidInput) for a bad domain id.
  static std::shared_ptr<Domain> acquire(const DdsSettings& settings);
  ~Domain();
  Domain(const Domain&) = delete;
  Domain& operator=(const Domain&) = delete;

  int id() const { return settings_.domain_id; }
  const DdsSettings& settings() const { return settings_; }
  /// The configuration given to Cyclone ("" when the domain existed already, created by other code).
  const std::string& configXml() const { return config_; }
  /// Problems with the configuration (kernel limits below the requested buffers, ...), also logged.
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  explicit Domain(const DdsSettings& settings);
  DdsSettings settings_;
  dds_entity_t handle_ = 0;  // 0 when the domain was created elsewhere
  std::string config_;
  std::vector<std::string> warnings_;
};

}  // namespace objrec::dds
