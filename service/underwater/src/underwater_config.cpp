// The `underwater:` config section over visitUnderwaterParams, by the core's config visitors.
#include "objrec/underwater/underwater_config.hpp"

#include "objrec/config_table.hpp"
#include "objrec/error.hpp"

#include <yaml-cpp/yaml.h>

namespace objrec::underwater {

using config_table::Range;

void validateUnderwaterParams(const UnderwaterParams& params) {
  UnderwaterParams copy = params;
  config_table::Validator v("underwater.");
  visitUnderwaterParams<Range>(copy, v);
  auto bad = [](const std::string& key, const std::string& what) {
    throw Error(ErrorCode::Config, "'underwater." + key + "' " + what);
  };
  if (params.enhance.contrast_mask.median_size % 2 == 0) bad("enhance.median_size", "must be odd");
  if (params.area.open_size > 0 && params.area.open_size % 2 == 0) bad("area.open_size", "must be odd or 0");
  if (params.shape.close_size > 0 && params.shape.close_size % 2 == 0) bad("shape.close_size", "must be odd or 0");
  if (!(params.shape.min_area < params.shape.max_area)) bad("shape.min_area", "must be below max_area");
  if (!(params.cylinder_fit.common.radius_min < params.cylinder_fit.common.radius_max))
    bad("cylinder_fit.radius_min", "must be below radius_max");
  const auto& sc = params.stereo_cylinder;
  if (sc.window % 2 == 0) bad("stereo_cylinder.window", "must be odd");
  if (sc.disparity_range % 16 != 0) bad("stereo_cylinder.disparity_range", "must be a multiple of 16");
  if (sc.refine_highpass_px % 2 == 0) bad("stereo_cylinder.refine_highpass_px", "must be odd");
}

namespace {

// Sets `path` (dot-separated, below the section) to `value` in `section`, creating mappings on the way.
void applyOverride(YAML::Node section, const std::string& assignment, const std::string& source) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw Error(ErrorCode::Config, source + ": override '" + assignment + "' is not KEY=VALUE");
  const std::string path = assignment.substr(0, eq), value = assignment.substr(eq + 1);
  std::vector<std::string> keys;
  std::size_t start = 0;
  for (std::size_t dot; (dot = path.find('.', start)) != std::string::npos; start = dot + 1) keys.push_back(path.substr(start, dot - start));
  keys.push_back(path.substr(start));
  std::vector<YAML::Node> chain{section};
  for (std::size_t i = 0; i + 1 < keys.size(); ++i) {
    YAML::Node next = chain.back()[keys[i]];
    if (!next.IsDefined() || next.IsNull()) next = YAML::Node(YAML::NodeType::Map);
    chain.back()[keys[i]] = next;
    chain.push_back(chain.back()[keys[i]]);
  }
  chain.back()[keys.back()] = YAML::Load(value);
}

}  // namespace

UnderwaterParams parseUnderwaterParams(const std::string& yaml, const std::string& source, const std::vector<std::string>& overrides) {
  YAML::Node root = config_table::parseRoot(yaml, source);
  YAML::Node section;
  if (root && root.IsMap() && root["underwater"]) section = root["underwater"];
  else if (root && root.IsMap() && (root["recognition"] || root["enrolment"] || root["stereo"] || root["dds"])) section = YAML::Node(YAML::NodeType::Map);
  else section = root;  // a file holding only the section's keys
  if (section && !section.IsNull() && !section.IsMap()) throw Error(ErrorCode::Config, source + ": 'underwater' must be a mapping");
  if (!overrides.empty()) {
    if (!section.IsDefined() || section.IsNull()) section = YAML::Node(YAML::NodeType::Map);
    for (const auto& o : overrides) applyOverride(section, o, source);
  }
  UnderwaterParams p;
  config_table::Reader reader(section, source);
  visitUnderwaterParams<Range>(p, reader);
  reader.checkUnknown(section);
  try {
    validateUnderwaterParams(p);
  } catch (const Error& e) {
    throw Error(ErrorCode::Config, source + ": " + e.what());
  }
  return p;
}

UnderwaterParams loadUnderwaterParams(const std::string& path, const std::vector<std::string>& overrides) {
  return parseUnderwaterParams(config_table::readConfigFile(path), path, overrides);
}

std::string underwaterParamsToYaml(const UnderwaterParams& params, bool documented) {
  UnderwaterParams copy = params;
  config_table::Writer w(documented);
  w.begin("underwater", "Underwater images (seed 000): enhancement, ROI_area, ROI_colour, ROI_shape, mono cylinder pose (objrec_underwater).");
  visitUnderwaterParams<Range>(copy, w);
  w.end();
  return w.str();
}

}  // namespace objrec::underwater
