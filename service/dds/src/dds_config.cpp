#include "objrec/dds/dds_config.hpp"

#include "objrec/config_table.hpp"
#include "objrec/error.hpp"

#include <filesystem>

namespace objrec::dds {

namespace {

using config_table::Range;

template <class V>
void visitDdsFileSettings(DdsFileSettings& s, V& v) {
  v.begin("dds", "DDS settings of every objrec program (objrec_dds).");
  v.text("security", s.security,
         "DDS Security identity folder made by scripts/make-security.sh (DIR/service, DIR/recognizer, DIR/enroller); "
         "relative to this file's folder; \"\" = off");
  v.begin("fleet", "Several objrec-service instances on one domain (docs/service.md, README \"Several instances\").");
  auto& f = s.fleet;
  v.field("member_timeout_ms", f.member_timeout_ms, "ms", Range{100, 600000},
          "an instance whose last status is older than this is taken for gone (service and client); 2-3 status periods");
  v.field("heartbeat_ms", f.heartbeat_ms, "ms", Range{20, 60000},
          "a service publishes its status at least this often, so that the others notice its death within takeover_ms");
  v.field("takeover_ms", f.takeover_ms, "ms", Range{60, 600000},
          "service: an instance silent this long no longer serves the unaddressed path and the ROS 2 topics, another takes them; >= 3 heartbeats, the same heartbeat_ms on every instance");
  v.field("join_wait_ms", f.join_wait_ms, "ms", Range{0, 600000},
          "a starting service listens this long for the others before it serves the unaddressed request path (the smallest live id serves it)");
  v.field("dedup_window", f.dedup_window, "", Range{1, 10000000},
          "request ids a service remembers: a request it has seen already is answered once");
  v.field("resend_after_ms", f.resend_after_ms, "ms", Range{0, 3600000},
          "client: a request unanswered this long is sent to another instance as well (same id, first answer wins); 0 = only when its instance is gone");
  v.field("max_attempts", f.max_attempts, "", Range{1, 100}, "client: instances one request is sent to at most");
  v.text("shard", f.shard,
         "service: the part K/N of a database split by objrec-enroll split that this instance serves (--shard); \"\" = the whole database");
  v.end();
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
  config_table::Validator check;
  visitDdsFileSettings(s, check);
  return s;
}

std::string ddsFileSettingsToYaml(const DdsFileSettings& settings, bool documented) {
  DdsFileSettings copy = settings;
  config_table::Writer w(documented);
  visitDdsFileSettings(copy, w);
  return w.str();
}

fleet::FleetParams chooseFleetParams(const std::string& config_path) {
  if (config_path.empty()) return {};
  return loadDdsFileSettings(config_path).fleet;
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
