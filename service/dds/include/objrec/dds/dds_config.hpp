// The `dds:` section of objrec's config file: objrec_dds's own, as `stereo:` is objrec_stereo's. Every tool that
// takes --config reads it; a command-line option given as well wins.
//
//   dds:
//     security: /etc/objrec/security/service   # DDS Security identity folder (scripts/make-security.sh); "" = off
#pragma once

#include <string>

namespace objrec::dds {

struct DdsFileSettings {
  /// DDS Security identity folder (DIR/service, DIR/recognizer or DIR/enroller of scripts/make-security.sh);
  /// a relative path is taken from the config file's folder. "" = no security.
  std::string security;
};

/// Parses the `dds:` section of a config file's text (absent = defaults). Throws Error(Config) for an unknown
/// key or a bad value.
DdsFileSettings parseDdsFileSettings(const std::string& yaml, const std::string& source = "config");
/// Loads the `dds:` section from a file (Error(NotFound) for a missing one), relative paths resolved.
DdsFileSettings loadDdsFileSettings(const std::string& path);

/// The security folder a tool uses: `option` (--security) when given, else the `dds.security` of the config
/// file `config_path` when one is given, else "".
std::string chooseSecurityFolder(const std::string& option, const std::string& config_path);

}  // namespace objrec::dds
