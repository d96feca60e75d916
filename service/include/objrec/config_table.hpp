// The visitors that read, print and validate a config table: a function that lists every parameter once,
//   v.begin(section, doc); v.field(key, value, unit, Range{lo, hi}, doc); ... v.end();
// (the core's visitConfig in service/src/config.cpp, objrec_stereo's visitStereoParams). One copy for both, so
// that the two sections of the one config file follow the same rules: every key optional, unknown keys and
// out-of-range values are errors naming the key. Included only by the two config sources (it brings yaml-cpp).
#pragma once

#include "objrec/error.hpp"
#include "objrec/pose.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iomanip>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace objrec::config_table {

/// A value's valid interval; unbounded by default.
struct Range {
  double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
};

/// An enum's spellings in the file.
template <class E>
using EnumNames = std::initializer_list<std::pair<const char*, E>>;

inline std::string pathOf(const std::vector<std::string>& stack, const std::string& key) {
  std::string s;
  for (const auto& k : stack) s += k + ".";
  return s + key;
}

/// 7 significant digits: what a float holds, and what the writer prints.
inline std::string number(double v) {
  std::ostringstream s;
  s << std::setprecision(7) << v;
  return s.str();
}

/// Reads values from YAML; remembers which keys it knew so that the rest can be reported as unknown.
class Reader {
 public:
  /// `unknown_hint` ends the unknown-key message; `foreign` top-level keys belong to another table.
  Reader(YAML::Node root, std::string source, std::string unknown_hint = "", std::set<std::string> foreign = {})
      : source_(std::move(source)), hint_(std::move(unknown_hint)), foreign_(std::move(foreign)) {
    nodes_.push_back(root.IsDefined() && root.IsMap() ? root : YAML::Node(YAML::NodeType::Undefined));
  }

  void begin(const char* name, const char*) {
    const YAML::Node parent = nodes_.back();  // const access never inserts keys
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
  void floats(const char* key, std::vector<float>& value, const char*, Range, const char*) {
    if (YAML::Node n = get(key)) value = numbers(key, n);
  }
  void vec3(const char* key, Eigen::Vector3f& value, const char*, const char*) {
    if (YAML::Node n = get(key)) {
      const std::vector<float> v = numbers(key, n);
      if (v.size() != 3) fail(key, "must have 3 numbers [x, y, z]");
      value = {v[0], v[1], v[2]};
    }
  }
  void transform(const char* key, Eigen::Isometry3d& value, const char*) {
    if (YAML::Node n = get(key)) {
      if (!n.IsSequence()) fail(key, "must be a list of 7 or 16 numbers");
      std::string text;
      for (float x : numbers(key, n)) text += (text.empty() ? "" : ",") + number(x);
      try {
        value = parseTransform(text);
      } catch (const Error& e) {
        fail(key, e.what());
      }
    }
  }
  /// `choices` words the names in the error message; by default "one of a, b, c".
  template <class E>
  void enumeration(const char* key, E& value, EnumNames<E> names, const char*, const char* choices = nullptr) {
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
      fail(key, "must be " + (choices ? std::string(choices) : "one of " + all) + ", not '" + s + "'");
    }
  }
  void text(const char* key, std::string& value, const char*) {
    if (YAML::Node n = get(key)) {
      if (!n.IsScalar()) fail(key, "must be a string");
      value = n.Scalar();
    }
  }

  /// Reports the first key under `node` that the table does not know.
  void checkUnknown(const YAML::Node& node, const std::vector<std::string>& stack = {}) const {
    if (!node || !node.IsMap()) return;
    for (const auto& kv : node) {
      // A list or mapping used as a key has no name to check (as<std::string> would throw yaml-cpp's exception).
      if (!kv.first.IsScalar())
        throw Error(ErrorCode::Config, source_ + ": line " + std::to_string(kv.first.Mark().line + 1) +
                                           ": a key must be a plain name, not a list or mapping" +
                                           (stack.empty() ? std::string() : " (under '" + pathOf({stack.begin(), stack.end() - 1}, stack.back()) + "')"));
      const std::string key = kv.first.Scalar();
      const std::string path = pathOf(stack, key);
      if (stack.empty() && foreign_.count(key)) continue;
      if (!known_.count(path)) throw Error(ErrorCode::Config, source_ + ": unknown key '" + path + "'" + hint_);
      if (kv.second.IsMap()) {
        auto deeper = stack;
        deeper.push_back(key);
        checkUnknown(kv.second, deeper);
      }
    }
  }

 private:
  // The value of `key` in the current section, or an undefined node when absent.
  YAML::Node get(const char* key) {
    known_.insert(pathOf(stack_, key));
    const YAML::Node n = nodes_.back();  // const: operator[] on a non-const node would insert the key
    if (!n.IsDefined() || !n.IsMap() || !n[key]) return YAML::Node(YAML::NodeType::Undefined);
    return n[key];
  }
  std::vector<float> numbers(const char* key, const YAML::Node& n) const {
    if (!n.IsSequence()) fail(key, "must be a list of numbers");
    std::vector<float> v;
    try {
      for (const auto& x : n) v.push_back(x.as<float>());
    } catch (const YAML::Exception&) {
      fail(key, "must be a list of numbers");
    }
    return v;
  }
  [[noreturn]] void fail(const char* key, const std::string& what) const {
    throw Error(ErrorCode::Config, source_ + ": '" + pathOf(stack_, key) + "' " + what);
  }
  std::string source_, hint_;
  std::set<std::string> foreign_;
  std::vector<YAML::Node> nodes_;
  std::vector<std::string> stack_;
  std::set<std::string> known_;
};

/// Emits YAML, with a comment per key (unit and range included) when `documented`.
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
    comment(unit, std::is_same_v<T, bool> ? Range{} : range, doc);
    out_ << indent() << key << ": ";
    if constexpr (std::is_same_v<T, bool>) out_ << (value ? "true" : "false");
    else if constexpr (std::is_floating_point_v<T>) out_ << number(value);
    else out_ << value;
    out_ << "\n";
  }
  void floats(const char* key, std::vector<float>& value, const char* unit, Range range, const char* doc) {
    comment(unit, range, doc);
    out_ << indent() << key << ": [";
    for (std::size_t i = 0; i < value.size(); ++i) out_ << (i ? ", " : "") << number(value[i]);
    out_ << "]\n";
  }
  void vec3(const char* key, Eigen::Vector3f& value, const char* unit, const char* doc) {
    std::vector<float> v{value.x(), value.y(), value.z()};
    floats(key, v, unit, {}, doc);
  }
  void transform(const char* key, Eigen::Isometry3d& value, const char* doc) {
    comment("", {}, doc);
    const PoseTQ p = toPoseTQ(value);
    out_ << indent() << key << ": [" << number(p.t.x()) << ", " << number(p.t.y()) << ", " << number(p.t.z()) << ", "
         << number(p.q.x()) << ", " << number(p.q.y()) << ", " << number(p.q.z()) << ", " << number(p.q.w()) << "]\n";
  }
  template <class E>
  void enumeration(const char* key, E& value, EnumNames<E> names, const char* doc, const char* = nullptr) {
    comment("", {}, doc);
    const char* s = "?";
    for (const auto& [name, e] : names)
      if (e == value) s = name;
    out_ << indent() << key << ": " << s << "\n";
  }
  void text(const char* key, std::string& value, const char* doc) {
    comment("", {}, doc);
    out_ << indent() << key << ": " << (value.empty() ? "\"\"" : value) << "\n";  // empty: "" (a bare key would read as null)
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

/// Checks ranges; `prefix` starts every key path it names (e.g. "stereo.").
class Validator {
 public:
  explicit Validator(std::string prefix = "") : prefix_(std::move(prefix)) {}
  void begin(const char* name, const char*) { stack_.push_back(name); }
  void end() { stack_.pop_back(); }
  template <class T>
  void field(const char* key, T& value, const char*, Range range, const char*) {
    if constexpr (!std::is_same_v<T, bool>) check(key, double(value), range);
  }
  void floats(const char* key, std::vector<float>& value, const char*, Range range, const char*) {
    if (value.empty()) fail(key, "must not be empty");
    for (float v : value) check(key, v, range);
  }
  void vec3(const char*, Eigen::Vector3f&, const char*, const char*) {}
  void transform(const char*, Eigen::Isometry3d&, const char*) {}
  template <class E>
  void enumeration(const char*, E&, EnumNames<E>, const char*, const char* = nullptr) {}
  void text(const char*, std::string&, const char*) {}

 private:
  void check(const char* key, double v, Range range) const {
    if (!(v >= range.lo && v <= range.hi))
      fail(key, "= " + number(v) + " is outside its valid range " + number(range.lo) + " .. " + number(range.hi));
  }
  [[noreturn]] void fail(const char* key, const std::string& what) const {
    throw Error(ErrorCode::Config, "'" + prefix_ + pathOf(stack_, key) + "' " + what);
  }
  std::string prefix_;
  std::vector<std::string> stack_;
};

/// Parses a config file's text: the root node, which must be a mapping (or empty). Throws Error(Config) naming
/// `source`.
inline YAML::Node parseRoot(const std::string& yaml, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw Error(ErrorCode::Config, source + ": not valid YAML: " + e.what());
  }
  if (root && !root.IsNull() && !root.IsMap()) throw Error(ErrorCode::Config, source + ": the top level must be a mapping");
  return root;
}

/// The text of a config file. Throws Error(NotFound) when it does not exist, Error(Io) when it cannot be read.
inline std::string readConfigFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    if (!std::filesystem::exists(path)) throw Error(ErrorCode::NotFound, "config file '" + path + "' does not exist");
    throw Error(ErrorCode::Io, "config file '" + path + "' cannot be read");
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace objrec::config_table
