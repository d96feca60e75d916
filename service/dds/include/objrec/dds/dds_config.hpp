// The `dds:` section of objrec's config file: objrec_dds's own, as `stereo:` is objrec_stereo's. Every tool that
// takes --config reads it; a command-line option given as well wins.
//
//   dds:
//     security: /etc/objrec/security/service   # DDS Security identity folder (scripts/make-security.sh); "" = off
//     fleet:                                    # several instances on one domain (fleet.hpp's FleetParams)
//       member_timeout_ms: 3000
//       heartbeat_ms: 200
//       takeover_ms: 700
//       join_wait_ms: 1500
//       dedup_window: 4096
//       resend_after_ms: 0
//       max_attempts: 3
#pragma once

#include "objrec/dds/fleet.hpp"

#include <string>

namespace objrec::dds {

struct DdsFileSettings {
  /// DDS Security identity folder (DIR/service, DIR/recognizer or DIR/enroller of scripts/make-security.sh);
  /// a relative path is taken from the config file's folder. "" = no security.
  std::string security;
  fleet::FleetParams fleet;  ///< dds.fleet: several instances on one domain
};

/// Parses the `dds:` section of a config file's text (absent = defaults). Throws Error(Config) for an unknown
/// key or a bad value.
DdsFileSettings parseDdsFileSettings(const std::string& yaml, const std::string& source = "config");
/// Loads the `dds:` section from a file (Error(NotFound) for a missing one), relative paths resolved.
DdsFileSettings loadDdsFileSettings(const std::string& path);

/// The `dds:` section as YAML; with `documented`, every key with its unit, range and meaning (print-config).
std::string ddsFileSettingsToYaml(const DdsFileSettings& settings, bool documented = true);

/// The config file's dds.fleet (the defaults without a file).
fleet::FleetParams chooseFleetParams(const std::string& config_path);

/// The security folder a tool uses: `option` (--security) when given, else the `dds.security` of the config
/// file `config_path` when one is given, else "".
std::string chooseSecurityFolder(const std::string& option, const std::string& config_path);

}  // namespace objrec::dds
