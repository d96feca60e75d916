#include "objrec/dds/dds_config.hpp"

#include "objrec/config_table.hpp"
#include "objrec/error.hpp"

#include <filesystem>

namespace objrec::dds {

namespace {

template <class V>
void visitDdsFileSettings(DdsFileSettings& s, V& v) {
  v.begin("dds", "DDS settings of every objrec program (objrec_dds).");
  v.text("security", s.security,
         "DDS Security identity folder made by scripts/make-security.sh (DIR/service, DIR/recognizer, DIR/enroller); "
         "relative to this file's folder; \"\" = off");
  v.end();
}

}  // namespace

DdsFileSettings parseDdsFileSettings(const std::string& yaml, const std::string& source) {
  const YAML::Node root = config_table::parseRoot(yaml, source);
  DdsFileSettings s;
  if (!root || !root.IsMap() || !root["dds"]) return s;
  // Only the `dds:` key is this table's; the rest of the file belongs to the other tables.
  YAML::Node only(YAML::NodeType::Map);
  only["dds"] = root["dds"];
  config_table::Reader reader(only, source);
  visitDdsFileSettings(s, reader);
  reader.checkUnknown(only);
  return s;
}

DdsFileSettings loadDdsFileSettings(const std::string& path) {
  DdsFileSettings s = parseDdsFileSettings(config_table::readConfigFile(path), path);
  namespace fs = std::filesystem;
  if (!s.security.empty() && fs::path(s.security).is_relative())
    s.security = (fs::path(path).parent_path() / s.security).lexically_normal().string();
  return s;
}

std::string chooseSecurityFolder(const std::string& option, const std::string& config_path) {
  if (!option.empty()) return option;
  if (config_path.empty()) return "";
  return loadDdsFileSettings(config_path).security;
}

}  // namespace objrec::dds
