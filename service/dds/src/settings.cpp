#include "objrec/dds/settings.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>

namespace objrec::dds {

namespace {

std::size_t readSysctl(const char* path) {
  std::ifstream in(path);
  std::size_t v = 0;
  if (in >> v) return v;
  return 0;
}

std::string bytes(std::size_t n) { return std::to_string(n) + "B"; }

std::string mib(std::size_t n) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f MiB", double(n) / (1024.0 * 1024.0));
  return buf;
}

bool isAddress(const std::string& s) { return !s.empty() && (std::isdigit(static_cast<unsigned char>(s[0])) || s.find(':') != std::string::npos); }

bool isLoopback(const std::string& s) { return s == "lo" || s == "127.0.0.1" || s == "localhost" || s == "::1"; }

std::string xmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

#ifndef OBJREC_DDS_SECURITY_PLUGIN_DIR
#define OBJREC_DDS_SECURITY_PLUGIN_DIR ""
#endif

// Debian installs Cyclone's security plugins outside the loader's path (libddsc0debian/), so they are named by
// their full path; the build records where CMake found them.
std::string pluginPath(const char* name) {
  namespace fs = std::filesystem;
  const std::string file = std::string("lib") + name + ".so";
  for (const char* dir : {OBJREC_DDS_SECURITY_PLUGIN_DIR, "/usr/lib/x86_64-linux-gnu/libddsc0debian",
                          "/usr/lib/aarch64-linux-gnu/libddsc0debian"}) {
    if (*dir && fs::exists(fs::path(dir) / file)) return (fs::path(dir) / file).string();
  }
  throw Error(ErrorCode::Config, "DDS Security: Cyclone's plugin " + file + " was not found (Debian package "
                                 "libddsc0debian, installed by scripts/setup.sh)");
}

}  // namespace

std::string securityXml(const std::string& folder) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path dir = fs::absolute(folder, ec);
  if (folder.empty() || !fs::is_directory(dir))
    throw Error(ErrorCode::Config, "DDS Security: '" + folder + "' is not a folder (make one with scripts/make-security.sh DIR)");
  std::string uri[std::size(kSecurityFiles)];
  for (std::size_t i = 0; i < std::size(kSecurityFiles); ++i) {
    const fs::path f = dir / kSecurityFiles[i];
    if (!fs::is_regular_file(f))
      throw Error(ErrorCode::Config, "DDS Security: " + f.string() + " is missing (an identity folder of "
                                     "scripts/make-security.sh holds " + std::to_string(std::size(kSecurityFiles)) + " files)");
    uri[i] = "file:" + xmlEscape(f.lexically_normal().string());
  }
  std::string x = "<Security><Authentication><Library path=\"" + xmlEscape(pluginPath("dds_security_auth")) +
                  "\" initFunction=\"init_authentication\" finalizeFunction=\"finalize_authentication\"/>";
  x += "<IdentityCA>" + uri[0] + "</IdentityCA><IdentityCertificate>" + uri[1] + "</IdentityCertificate><PrivateKey>" +
       uri[2] + "</PrivateKey></Authentication>";
  x += "<AccessControl><Library path=\"" + xmlEscape(pluginPath("dds_security_ac")) +
       "\" initFunction=\"init_access_control\" finalizeFunction=\"finalize_access_control\"/>";
  x += "<PermissionsCA>" + uri[3] + "</PermissionsCA><Governance>" + uri[4] + "</Governance><Permissions>" + uri[5] +
       "</Permissions></AccessControl>";
  x += "<Cryptographic><Library path=\"" + xmlEscape(pluginPath("dds_security_crypto")) +
       "\" initFunction=\"init_crypto\" finalizeFunction=\"finalize_crypto\"/></Cryptographic></Security>";
  return x;
}

std::size_t maxSampleBytes(const SampleLimits& l) {
  const std::size_t d2 = l.stereo_downscale * l.stereo_downscale;
  const std::size_t cloud = l.max_points * l.point_bytes;
  const std::size_t stereo_pair = 2 * d2 * l.max_points * l.pixel_bytes;
  const std::size_t depth_and_intensity = 2 * l.max_points * l.pixel_bytes;
  return std::max({cloud, stereo_pair, depth_and_intensity}) + l.margin_bytes;
}

KernelBufferLimits readKernelBufferLimits() {
  return {readSysctl("/proc/sys/net/core/rmem_max"), readSysctl("/proc/sys/net/core/wmem_max")};
}

std::string cycloneConfigXml(const DdsSettings& s, bool use_min_receive, bool use_min_send) {
  const bool loopback = isLoopback(s.network_interface);
  std::string x = "<CycloneDDS><Domain Id=\"any\"><General>";
  if (loopback) {
    x += "<Interfaces><NetworkInterface name=\"lo\"/></Interfaces><AllowMulticast>false</AllowMulticast>";
  } else if (!s.network_interface.empty()) {
    x += std::string("<Interfaces><NetworkInterface ") + (isAddress(s.network_interface) ? "address" : "name") + "=\"" +
         xmlEscape(s.network_interface) + "\"/></Interfaces>";
  }
  x += "<MaxMessageSize>65500B</MaxMessageSize><FragmentSize>65000B</FragmentSize></General>";
  if (loopback) {
    // No multicast on lo: discover the other participants of this host by unicast, on the ports of the
    // participant indices 0..max (each participant takes the first free index).
    x += "<Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>" +
         std::to_string(s.max_participants_per_host) +
         "</MaxAutoParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery>";
  }
  x += "<Internal>";
  x += std::string("<SocketReceiveBufferSize ") + (use_min_receive ? "min" : "max") + "=\"" + bytes(s.socket_buffer_bytes) + "\"/>";
  x += std::string("<SocketSendBufferSize ") + (use_min_send ? "min" : "max") + "=\"" + bytes(s.socket_buffer_bytes) + "\"/>";
  x += "<Watermarks><WhcHigh>" + bytes(s.whc_high_bytes) + "</WhcHigh></Watermarks>";
  if (s.max_sample_bytes > 0) x += "<MaxSampleSize>" + bytes(s.max_sample_bytes) + "</MaxSampleSize>";
  // How many samples the receive path may hold at once (each up to MaxSampleSize): see DdsSettings.
  x += "<DefragReliableMaxSamples>" + std::to_string(s.defrag_reliable_max_samples) + "</DefragReliableMaxSamples>";
  x += "<DefragUnreliableMaxSamples>" + std::to_string(s.defrag_unreliable_max_samples) + "</DefragUnreliableMaxSamples>";
  x += "<PrimaryReorderMaxSamples>" + std::to_string(s.reorder_max_samples) + "</PrimaryReorderMaxSamples>";
  x += "<SecondaryReorderMaxSamples>" + std::to_string(s.reorder_max_samples) + "</SecondaryReorderMaxSamples>";
  x += "<DeliveryQueueMaxSamples>" + std::to_string(s.delivery_queue_max_samples) + "</DeliveryQueueMaxSamples>";
  x += "</Internal>";
  if (!s.security_folder.empty()) x += securityXml(s.security_folder);
  x += "</Domain></CycloneDDS>";
  return x;
}

// ---- Domain ------------------------------------------------------------------------------------------------

Domain::Domain(const DdsSettings& settings) : settings_(settings) {
  if (settings.domain_id < 0 || settings.domain_id > 232)
    throw Error(ErrorCode::InvalidInput, "DDS domain id must be in 0..232, got " + std::to_string(settings.domain_id));

  // Socket buffers: min= where the kernel allows the size, max= (best effort, with a warning) where it does not.
  const KernelBufferLimits k = readKernelBufferLimits();
  bool min_rcv = k.rmem_max >= settings.socket_buffer_bytes;
  bool min_snd = k.wmem_max >= settings.socket_buffer_bytes;
  auto limitWarning = [&](const char* name, std::size_t have) {
    warnings_.push_back(std::string("net.core.") + name + " is " + (have ? mib(have) : std::string("unknown")) +
                        ", below the " + mib(settings.socket_buffer_bytes) +
                        " socket buffer objrec asks for multi-megabyte clouds: using what the kernel allows "
                        "(expect retransmissions with large clouds); raise it with `sysctl -w net.core." + name + "=" +
                        std::to_string(settings.socket_buffer_bytes) + "`");
  };
  if (!min_rcv) limitWarning("rmem_max", k.rmem_max);
  if (!min_snd) limitWarning("wmem_max", k.wmem_max);

  std::string user;
  if (const char* uri = std::getenv("CYCLONEDDS_URI"); uri && *uri) user = uri;
  auto compose = [&]() {
    config_ = cycloneConfigXml(settings, min_rcv, min_snd);
    return user.empty() ? config_ : config_ + "," + user;
  };

  dds_entity_t h = dds_create_domain(dds_domainid_t(settings.domain_id), compose().c_str());
  if (h < 0 && h != DDS_RETCODE_PRECONDITION_NOT_MET && (min_rcv || min_snd)) {
    // The kernel refused a min= buffer after all (a container's limits can differ from what /proc says).
    warnings_.push_back(std::string("dds_create_domain with min= socket buffers failed (") + dds_strretcode(h) +
                        "): retrying with max=, i.e. whatever buffer the kernel grants");
    min_rcv = min_snd = false;
    h = dds_create_domain(dds_domainid_t(settings.domain_id), compose().c_str());
  }
  if (h == DDS_RETCODE_PRECONDITION_NOT_MET) {
    // The domain exists in this process already, created by code that did not go through Domain::acquire.
    warnings_.push_back("DDS domain " + std::to_string(settings.domain_id) +
                        " already existed in this process: objrec's Cyclone settings (message size, socket buffers) "
                        "were not applied to it");
    config_.clear();
    h = 0;
  } else {
    check(h, "dds_create_domain", "domain " + std::to_string(settings.domain_id));
  }
  handle_ = h;
  for (const auto& w : warnings_) spdlog::warn("{}", w);
  spdlog::debug("DDS domain {}: {}", settings.domain_id, config_);
}

Domain::~Domain() {
  if (handle_ > 0) {
    const dds_return_t rc = dds_delete(handle_);
    if (rc < 0 && rc != DDS_RETCODE_ALREADY_DELETED)
      spdlog::warn("dds_delete(domain {}): {}", settings_.domain_id, dds_strretcode(rc));
  }
}

std::shared_ptr<Domain> Domain::acquire(const DdsSettings& settings) {
  static std::mutex mutex;
  static std::map<int, std::weak_ptr<Domain>> domains;
  std::lock_guard<std::mutex> lock(mutex);
  if (auto d = domains[settings.domain_id].lock()) {
    if (d->settings().network_interface != settings.network_interface)
      spdlog::warn("DDS domain {} is already in use in this process with network interface '{}'; '{}' is ignored",
                   settings.domain_id, d->settings().network_interface, settings.network_interface);
    return d;
  }
  std::shared_ptr<Domain> d(new Domain(settings));
  domains[settings.domain_id] = d;
  return d;
}

}  // namespace objrec::dds
