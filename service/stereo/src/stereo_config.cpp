// The `stereo:` config section: reading, printing and validation over visitStereoParams (stereo_config.hpp),
// with the same rules as the core's config: every key optional, unknown keys and out-of-range values are errors
// that name the key.
#include "objrec/stereo/stereo_config.hpp"

#include "objrec/error.hpp"
#include "objrec/pose.hpp"
#include "objrec/stereo/world_frame.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <set>
#include <sstream>

namespace objrec::stereo {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
struct Range {
  double lo = -kInf, hi = kInf;
};

std::string pathOf(const std::vector<std::string>& stack, const std::string& key) {
  std::string s;
  for (const auto& k : stack) s += k + ".";
  return s + key;
}

std::string number(double v) {
  std::ostringstream s;
  s << std::setprecision(7) << v;
  return s.str();
}

class Reader {
 public:
  Reader(YAML::Node root, std::string source) : source_(std::move(source)) { nodes_.push_back(root); }
  void begin(const char* name, const char*) {
    const YAML::Node parent = nodes_.back();
    YAML::Node child(YAML::NodeType::Undefined);
    if (parent.IsDefined() && parent.IsMap() && parent[name]) child = parent[name];
    if (child.IsDefined() && !child.IsNull() && !child.IsMap()) fail(name, "must be a mapping");
    known_.insert(pathOf(stack_, name));
    stack_.push_back(name);
    nodes_.push_back(child);
  }
  void end() {
    stack_.pop_back();
    nodes_.pop_back();
  }
  template <class T>
  void field(const char* key, T& value, const char*, Range, const char*) {
    if (YAML::Node n = get(key)) {
      try {
        if constexpr (std::is_same_v<T, bool>) {
          value = n.as<bool>();
        } else if constexpr (std::is_floating_point_v<T>) {
          value = T(n.as<double>());
        } else {
          const double d = n.as<double>();
          if (d != std::floor(d)) fail(key, "must be an integer");
          value = T(n.as<long long>());
        }
      } catch (const YAML::Exception&) {
        fail(key, std::string("has an invalid value '") + n.Scalar() + "'");
      }
    }
  }
  template <class E>
  void enumeration(const char* key, E& value, EnumNames<E> names, const char*) {
    if (YAML::Node n = get(key)) {
      const std::string s = n.IsScalar() ? n.Scalar() : std::string("?");
      std::string all;
      for (const auto& [name, e] : names) {
        if (s == name) {
          value = e;
          return;
        }
        all += (all.empty() ? "" : ", ") + std::string(name);
      }
      fail(key, "must be one of " + all + ", not '" + s + "'");
    }
  }
  void text(const char* key, std::string& value, const char*) {
    if (YAML::Node n = get(key)) {
      if (!n.IsScalar()) fail(key, "must be a string");
      value = n.Scalar();
    }
  }
  void transform(const char* key, Eigen::Isometry3d& value, const char*) {
    if (YAML::Node n = get(key)) {
      if (!n.IsSequence()) fail(key, "must be a list of 7 or 16 numbers");
      std::string txt;
      try {
        for (const auto& x : n) txt += (txt.empty() ? "" : ",") + number(x.as<double>());
      } catch (const YAML::Exception&) {
        fail(key, "must be a list of numbers");
      }
      try {
        value = parseTransform(txt);
      } catch (const Error& e) {
        fail(key, e.what());
      }
    }
  }
  void checkUnknown(const YAML::Node& node, const std::vector<std::string>& stack) const {
    if (!node || !node.IsMap()) return;
    for (const auto& kv : node) {
      const std::string key = kv.first.as<std::string>();
      const std::string path = pathOf(stack, key);
      if (!known_.count(path)) throw Error(ErrorCode::Config, source_ + ": unknown key '" + path + "'");
      if (kv.second.IsMap()) {
        auto deeper = stack;
        deeper.push_back(key);
        checkUnknown(kv.second, deeper);
      }
    }
  }

 private:
  YAML::Node get(const char* key) {
    known_.insert(pathOf(stack_, key));
    const YAML::Node n = nodes_.back();
    if (!n.IsDefined() || !n.IsMap() || !n[key]) return YAML::Node(YAML::NodeType::Undefined);
    return n[key];
  }
  [[noreturn]] void fail(const char* key, const std::string& what) const {
    throw Error(ErrorCode::Config, source_ + ": '" + pathOf(stack_, key) + "' " + what);
  }
  std::string source_;
  std::vector<YAML::Node> nodes_;
  std::vector<std::string> stack_;
  std::set<std::string> known_;
};

class Writer {
 public:
  explicit Writer(bool documented) : documented_(documented) {}
  void begin(const char* name, const char* doc) {
    if (documented_ && doc) out_ << indent() << "# " << doc << "\n";
    out_ << indent() << name << ":\n";
    ++depth_;
  }
  void end() { --depth_; }
  template <class T>
  void field(const char* key, T& value, const char* unit, Range range, const char* doc) {
    if constexpr (std::is_same_v<T, bool>) comment(unit, {}, doc);
    else comment(unit, range, doc);
    out_ << indent() << key << ": ";
    if constexpr (std::is_same_v<T, bool>) out_ << (value ? "true" : "false");
    else if constexpr (std::is_floating_point_v<T>) out_ << number(value);
    else out_ << value;
    out_ << "\n";
  }
  template <class E>
  void enumeration(const char* key, E& value, EnumNames<E> names, const char* doc) {
    comment("", {}, doc);
    const char* s = "?";
    for (const auto& [name, e] : names)
      if (e == value) s = name;
    out_ << indent() << key << ": " << s << "\n";
  }
  void text(const char* key, std::string& value, const char* doc) {
    comment("", {}, doc);
    out_ << indent() << key << ": " << value << "\n";
  }
  void transform(const char* key, Eigen::Isometry3d& value, const char* doc) {
    comment("", {}, doc);
    const PoseTQ p = toPoseTQ(value);
    out_ << indent() << key << ": [" << number(p.t.x()) << ", " << number(p.t.y()) << ", " << number(p.t.z()) << ", "
         << number(p.q.x()) << ", " << number(p.q.y()) << ", " << number(p.q.z()) << ", " << number(p.q.w()) << "]\n";
  }
  std::string str() const { return out_.str(); }

 private:
  void comment(const char* unit, Range range, const char* doc) {
    if (!documented_) return;
    out_ << indent() << "# " << doc;
    if (unit && *unit) out_ << " [" << unit << "]";
    if (std::isfinite(range.lo) || std::isfinite(range.hi))
      out_ << " (range " << number(range.lo) << " .. " << number(range.hi) << ")";
    out_ << "\n";
  }
  std::string indent() const { return std::string(std::size_t(depth_) * 2, ' '); }
  bool documented_;
  int depth_ = 0;
  std::ostringstream out_;
};

class Validator {
 public:
  void begin(const char* name, const char*) { stack_.push_back(name); }
  void end() { stack_.pop_back(); }
  template <class T>
  void field(const char* key, T& value, const char*, Range range, const char*) {
    if constexpr (!std::is_same_v<T, bool>) {
      const double v = double(value);
      if (!(v >= range.lo && v <= range.hi)) fail(key, "= " + number(v) + " is outside its valid range " + number(range.lo) + " .. " + number(range.hi));
    }
  }
  template <class E>
  void enumeration(const char*, E&, EnumNames<E>, const char*) {}
  void text(const char*, std::string&, const char*) {}
  void transform(const char*, Eigen::Isometry3d&, const char*) {}
  [[noreturn]] void fail(const char* key, const std::string& what) const {
    throw Error(ErrorCode::Config, "'stereo." + pathOf(stack_, key) + "' " + what);
  }

 private:
  std::vector<std::string> stack_;
};

}  // namespace

const char* toString(MatcherKind k) { return k == MatcherKind::SemiGlobal ? "sgbm" : "bm"; }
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
  Validator v;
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
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw Error(ErrorCode::Config, source + ": not valid YAML: " + e.what());
  }
  if (root && !root.IsNull() && !root.IsMap()) throw Error(ErrorCode::Config, source + ": the top level must be a mapping");
  YAML::Node section = root;
  if (root && root.IsMap() && root["stereo"]) section = root["stereo"];
  else if (root && root.IsMap() && (root["recognition"] || root["enrolment"])) section = YAML::Node();  // a main config without the section
  if (section && !section.IsNull() && !section.IsMap()) throw Error(ErrorCode::Config, source + ": 'stereo' must be a mapping");
  StereoParams p;
  Reader reader(section && section.IsMap() ? section : YAML::Node(YAML::NodeType::Undefined), source);
  visitStereoParams<Range>(p, reader);
  reader.checkUnknown(section, {});
  try {
    validateStereoParams(p);
  } catch (const Error& e) {
    throw Error(ErrorCode::Config, source + ": " + e.what());
  }
  return p;
}

StereoParams loadStereoParams(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    if (!std::filesystem::exists(path)) throw Error(ErrorCode::NotFound, "config file '" + path + "' does not exist");
    throw Error(ErrorCode::Io, "config file '" + path + "' cannot be read");
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return parseStereoParams(ss.str(), path);
}

std::string stereoParamsToYaml(const StereoParams& params, bool documented) {
  StereoParams copy = params;
  Writer w(documented);
  w.begin("stereo", "Stereo pairs and depth images -> organized cloud in the world frame (objrec_stereo).");
  visitStereoParams<Range>(copy, w);
  w.end();
  return w.str();
}

}  // namespace objrec::stereo
