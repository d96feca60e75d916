// The `stereo:` config section: reading, printing and validation over visitStereoParams (stereo_config.hpp),
// by the core's config visitors (objrec/config_table.hpp), so both sections follow the same rules.
#include "objrec/stereo/stereo_config.hpp"

#include "objrec/config_table.hpp"
#include "objrec/error.hpp"
#include "objrec/stereo/census_sgm.hpp"
#include "objrec/stereo/world_frame.hpp"

#include <yaml-cpp/yaml.h>


namespace objrec::stereo {

using config_table::Range;

const char* toString(MatcherKind k) {
  switch (k) {
    case MatcherKind::BlockMatching: return "bm";
    case MatcherKind::SemiGlobal: return "sgbm";
    case MatcherKind::Accurate: return "accurate";
    case MatcherKind::Fast: return "fast";
  }
  return "bm";
}
const char* toString(SgbmMode m) {
  switch (m) {
    case SgbmMode::Sgbm: return "sgbm";
    case SgbmMode::HH: return "hh";
    case SgbmMode::Sgbm3Way: return "sgbm_3way";
    case SgbmMode::HH4: return "hh4";
  }
  return "sgbm";
}
const char* toString(WorldSource s) {
  switch (s) {
    case WorldSource::None: return "none";
    case WorldSource::Marker: return "marker";
    case WorldSource::Fixed: return "fixed";
  }
  return "none";
}

void validateStereoParams(const StereoParams& params) {
  StereoParams copy = params;
  config_table::Validator v("stereo.");
  visitStereoParams<Range>(copy, v);
  auto bad = [](const std::string& key, const std::string& what) {
    throw Error(ErrorCode::Config, "'stereo." + key + "' " + what);
  };
  const auto& m = params.matcher;
  if (m.prefilter_size % 2 == 0) bad("matcher.prefilter_size", "must be odd");
  if (m.correlation_window_size % 2 == 0) bad("matcher.correlation_window_size", "must be odd");
  if (m.algorithm == MatcherKind::BlockMatching && m.correlation_window_size < 5)
    bad("matcher.correlation_window_size", "must be at least 5 for block matching");
  if (m.disparity_range % 16 != 0) bad("matcher.disparity_range", "must be a multiple of 16 (OpenCV's matchers need it)");
  if (m.algorithm == MatcherKind::SemiGlobal && m.P2 <= m.P1) bad("matcher.P2", "must exceed P1");
  if (m.algorithm == MatcherKind::Accurate || m.algorithm == MatcherKind::Fast) {
    const CensusSgmParams& c = m.algorithm == MatcherKind::Fast ? params.fast : params.accurate;
    checkCensusSgmParams(c, std::string("stereo.") + toString(m.algorithm) + ".");
    if (params.post.lr_check || params.post.wls || params.post.subpixel)
      bad("post", std::string("filters (lr_check, wls, subpixel) apply to bm and sgbm only; the ") + toString(m.algorithm) +
                      " matcher has its own left-right check, sub-pixel step and hole filling");
  }
  if (!(params.reproject.max_depth > params.reproject.min_depth)) bad("reproject.max_depth", "must exceed min_depth");
  if (!(params.depth.max_depth > params.depth.min_depth)) bad("depth.max_depth", "must exceed min_depth");
  if (params.post.min_confidence > 0 && !params.post.wls) bad("post.min_confidence", "needs post.wls (the confidence comes from it)");
  try {
    arucoDictionaryId(params.world.marker.dictionary);
  } catch (const Error& e) {
    bad("world.marker_dictionary", e.what());
  }
}

StereoParams parseStereoParams(const std::string& yaml, const std::string& source) {
  const YAML::Node root = config_table::parseRoot(yaml, source);
  YAML::Node section = root;
  if (root && root.IsMap() && root["stereo"]) section = root["stereo"];
  else if (root && root.IsMap() && (root["recognition"] || root["enrolment"] || root["underwater"] || root["dds"])) section = YAML::Node();  // a main config without the section
  if (section && !section.IsNull() && !section.IsMap()) throw Error(ErrorCode::Config, source + ": 'stereo' must be a mapping");
  StereoParams p;
  config_table::Reader reader(section, source);
  visitStereoParams<Range>(p, reader);
  reader.checkUnknown(section);
  try {
    validateStereoParams(p);
  } catch (const Error& e) {
    throw Error(ErrorCode::Config, source + ": " + e.what());
  }
  return p;
}

StereoParams loadStereoParams(const std::string& path) {
  return parseStereoParams(config_table::readConfigFile(path), path);
}

std::string stereoParamsToYaml(const StereoParams& params, bool documented) {
  StereoParams copy = params;
  config_table::Writer w(documented);
  w.begin("stereo", "Stereo pairs and depth images -> organized cloud in the world frame (objrec_stereo).");
  visitStereoParams<Range>(copy, w);
  w.end();
  return w.str();
}

}  // namespace objrec::stereo
