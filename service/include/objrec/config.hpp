// Reading and printing the one configuration file (YAML) that the service, the tools and the tests share.
// Every key is optional: a missing key keeps its documented default. Unknown keys and out-of-range values are
// errors that name the key, so that a typo never silently falls back to a default.
#pragma once

#include "objrec/params.hpp"

#include <string>

namespace objrec {

/// Loads a YAML config file. Throws Error(NotFound) for a missing file, Error(Config) for a bad key or value.
Config loadConfig(const std::string& path);

/// Parses YAML text; `source` names it in error messages.
Config parseConfig(const std::string& yaml, const std::string& source = "config");

/// The config as YAML. With `documented`, every key is preceded by a comment giving its unit, valid range and
/// meaning: this is what `print-config` shows, and it is itself a valid config file.
std::string configToYaml(const Config& config, bool documented = true);

/// Checks every value against its documented range; throws Error(Config) naming the first bad key.
void validateConfig(const Config& config);

}  // namespace objrec
