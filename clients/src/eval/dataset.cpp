#include "objrec/eval/dataset.hpp"

#include "objrec/cloud_io.hpp"
#include "objrec/error.hpp"
#include "objrec/result.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unordered_map>

namespace objrec::eval {
namespace {

namespace fs = std::filesystem;

const char* const kColumns[] = {"id", "object", "tx", "ty", "tz", "qx", "qy", "qz", "qw"};
constexpr std::size_t kNumColumns = 9;

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string where(const std::string& source, int line) { return source + ":" + std::to_string(line); }

[[noreturn]] void invalid(const std::string& source, int line, const std::string& what) {
  throw Error(ErrorCode::InvalidInput, where(source, line) + ": " + what);
}

/// Parses a whole field as a finite number (locale-independent).
bool parseNumber(const std::string& field, double& out) {
  std::string s = trim(field);
  if (!s.empty() && s[0] == '+') s.erase(0, 1);
  if (s.empty()) return false;
  const char* end = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(s.data(), end, out);
  return ec == std::errc() && ptr == end && std::isfinite(out);
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::Io, "cannot read '" + path + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool isCloudFile(const fs::path& p) {
  const std::string ext = lower(p.extension().string());
  return ext == ".pcd" || ext == ".ply";
}

}  // namespace

std::vector<std::string> Dataset::objectNames() const {
  std::vector<std::string> names;
  for (const auto& [name, views] : models) names.push_back(name);
  return names;
}

std::size_t Dataset::instanceCount() const {
  std::size_t n = 0;
  for (const auto& q : queries) n += q.truth.size();
  return n;
}

std::vector<std::string> splitCsvLine(const std::string& line) {
  std::vector<std::string> fields;
  std::string cur;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"') {
        if (i + 1 < line.size() && line[i + 1] == '"') {
          cur += '"';
          ++i;
        } else {
          quoted = false;
        }
      } else {
        cur += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.push_back(cur);
      cur.clear();
    } else if (c == '\r' && i + 1 == line.size()) {
      // CRLF line ending
    } else {
      cur += c;
    }
  }
  fields.push_back(cur);
  return fields;
}

std::vector<QueryEntry> parseQueriesCsv(const std::string& text, const std::string& source) {
  std::vector<QueryEntry> entries;
  std::unordered_map<std::string, std::size_t> by_id;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  bool header_seen = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (line_no == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);  // UTF-8 byte order mark
    if (trim(line).empty()) continue;
    std::vector<std::string> fields = splitCsvLine(line);
    for (auto& f : fields) f = trim(f);
    if (!header_seen) {
      header_seen = true;
      std::string got;
      for (std::size_t i = 0; i < fields.size(); ++i) got += (i ? "," : "") + fields[i];
      bool ok = fields.size() >= kNumColumns;
      for (std::size_t i = 0; ok && i < kNumColumns; ++i) ok = lower(fields[i]) == kColumns[i];
      if (!ok)
        invalid(source, line_no,
                "header must start with the columns id,object,tx,ty,tz,qx,qy,qz,qw in this order (extra columns may "
                "follow), got '" + got + "'");
      continue;
    }
    if (fields.size() < kNumColumns)
      invalid(source, line_no, "expected at least 9 fields (id,object,tx,ty,tz,qx,qy,qz,qw), got " +
                                   std::to_string(fields.size()));
    GroundTruthRow row;
    row.line = line_no;
    const std::string& id = fields[0];
    row.object = fields[1];
    if (id.empty()) invalid(source, line_no, "empty id");
    if (id.find_first_of("/\\") != std::string::npos || id == "." || id == "..")
      invalid(source, line_no, "id '" + id + "' is not a file name (queries/<id>.pcd|.ply)");
    if (row.object.empty()) invalid(source, line_no, "empty object for id '" + id + "'");
    std::size_t empty = 0;
    for (std::size_t i = 2; i < kNumColumns; ++i) empty += fields[i].empty() ? 1 : 0;
    if (empty != 0 && empty != 7)
      invalid(source, line_no, "pose of '" + id + "' is partial: give all of tx,ty,tz,qx,qy,qz,qw or none");
    if (empty == 0) {
      double v[7];
      for (std::size_t i = 0; i < 7; ++i)
        if (!parseNumber(fields[i + 2], v[i]))
          invalid(source, line_no, std::string("column ") + kColumns[i + 2] + " of '" + id + "': '" + fields[i + 2] +
                                       "' is not a finite number");
      PoseTQ pose;
      pose.t = {v[0], v[1], v[2]};
      pose.q = Eigen::Quaterniond(v[6], v[3], v[4], v[5]);
      const double norm = pose.q.norm();
      if (norm < 1e-9) invalid(source, line_no, "quaternion of '" + id + "' is zero");
      if (std::abs(norm - 1.0) > 1e-2) {
        std::ostringstream msg;
        msg << "quaternion of '" << id << "' has norm " << norm << ", expected a unit quaternion (x,y,z,w)";
        invalid(source, line_no, msg.str());
      }
      pose.q.normalize();
      row.pose = pose;
    }
    auto it = by_id.find(id);
    if (it == by_id.end()) {
      by_id.emplace(id, entries.size());
      QueryEntry e;
      e.id = id;
      e.truth.push_back(row);
      entries.push_back(std::move(e));
    } else {
      entries[it->second].truth.push_back(row);
    }
  }
  if (!header_seen) invalid(source, 1, "empty file: expected the header id,object,tx,ty,tz,qx,qy,qz,qw");
  return entries;
}

Dataset loadDataset(const std::string& dir, const DatasetOptions& options) {
  std::error_code ec;
  const fs::path root(dir);
  if (!fs::is_directory(root, ec)) throw Error(ErrorCode::NotFound, "dataset folder '" + dir + "' does not exist");
  Dataset ds;
  ds.root = dir;

  // models/<object>/<view>.pcd|.ply
  const fs::path models = root / "models";
  if (fs::is_directory(models, ec)) {
    for (const auto& obj : fs::directory_iterator(models)) {
      if (!obj.is_directory()) continue;
      std::vector<ModelViewFile> views;
      for (const auto& f : fs::directory_iterator(obj.path())) {
        if (!f.is_regular_file() || !isCloudFile(f.path())) continue;
        views.push_back({obj.path().filename().string(), f.path().stem().string(), f.path().string()});
      }
      std::sort(views.begin(), views.end(), [](const ModelViewFile& a, const ModelViewFile& b) {
        return a.view != b.view ? a.view < b.view : a.path < b.path;
      });
      if (!views.empty()) ds.models.emplace(obj.path().filename().string(), std::move(views));
    }
    if (options.require_models && ds.models.empty())
      throw Error(ErrorCode::NotFound, "dataset '" + dir + "': models/ holds no <object>/<view>.pcd|.ply file");
  } else if (options.require_models) {
    throw Error(ErrorCode::NotFound, "dataset '" + dir + "' has no models/ folder");
  }

  // queries.csv
  const fs::path csv = root / "queries.csv";
  if (!fs::is_regular_file(csv, ec)) throw Error(ErrorCode::NotFound, "dataset '" + dir + "' has no queries.csv");
  ds.queries = parseQueriesCsv(readFile(csv.string()), csv.string());
  if (ds.queries.empty()) throw Error(ErrorCode::InvalidInput, csv.string() + ": no query rows after the header");

  // queries/<id>.pcd|.ply, and objects known
  const fs::path qdir = root / "queries";
  if (!fs::is_directory(qdir, ec)) throw Error(ErrorCode::NotFound, "dataset '" + dir + "' has no queries/ folder");
  for (auto& q : ds.queries) {
    const fs::path pcd = qdir / (q.id + ".pcd");
    const fs::path ply = qdir / (q.id + ".ply");
    const bool has_pcd = fs::is_regular_file(pcd, ec);
    const bool has_ply = fs::is_regular_file(ply, ec);
    const std::string at = where(csv.string(), q.truth.front().line);
    if (has_pcd && has_ply)
      throw Error(ErrorCode::InvalidInput, at + ": query '" + q.id + "' has both " + pcd.string() + " and " +
                                               ply.string() + "; keep one");
    if (!has_pcd && !has_ply)
      throw Error(ErrorCode::NotFound, at + ": query file for '" + q.id + "' is missing (tried " + pcd.string() +
                                           " and " + ply.string() + ")");
    q.cloud_path = (has_pcd ? pcd : ply).string();
    if (options.require_models)
      for (const auto& row : q.truth)
        if (row.object != kUnknownObject && !ds.models.count(row.object))
          throw Error(ErrorCode::InvalidInput, where(csv.string(), row.line) + ": object '" + row.object +
                                                   "' of query '" + q.id + "' is neither a folder under " +
                                                   models.string() + " nor '" + kUnknownObject + "'");
  }

  // dataset.json (optional)
  const fs::path hints = root / "dataset.json";
  if (fs::is_regular_file(hints, ec)) {
    try {
      ds.hints = nlohmann::json::parse(readFile(hints.string()));
    } catch (const nlohmann::json::exception& e) {
      throw Error(ErrorCode::InvalidInput, hints.string() + ": not valid JSON: " + e.what());
    }
    if (!ds.hints.is_object()) throw Error(ErrorCode::InvalidInput, hints.string() + ": expected a JSON object");
    if (ds.hints.contains("crop_box")) {
      const auto& box = ds.hints["crop_box"];
      bool ok = box.is_array() && box.size() == 6;
      for (std::size_t i = 0; ok && i < 6; ++i) ok = box[i].is_number() && std::isfinite(box[i].get<double>());
      if (!ok)
        throw Error(ErrorCode::InvalidInput,
                    hints.string() + ": crop_box must be [xmin,ymin,zmin,xmax,ymax,zmax] (six numbers), got " +
                        box.dump());
      Aabb a;
      a.min = Eigen::Vector3f(box[0].get<float>(), box[1].get<float>(), box[2].get<float>());
      a.max = Eigen::Vector3f(box[3].get<float>(), box[4].get<float>(), box[5].get<float>());
      if (!a.valid()) throw Error(ErrorCode::InvalidInput, hints.string() + ": crop_box has a min above its max: " + box.dump());
      ds.crop_box = a;
    }
  }
  return ds;
}

Points3f loadModelPoints(const Dataset& dataset, const std::string& object,
                         const std::function<PointCloud(const std::string&, const InputLimits&)>& load) {
  auto it = dataset.models.find(object);
  if (it == dataset.models.end() || it->second.empty())
    throw Error(ErrorCode::NotFound, "dataset '" + dataset.root + "' has no model views for object '" + object + "'");
  Points3f all;
  for (const auto& view : it->second) {
    const PointCloud cloud = load ? load(view.path, InputLimits{}) : loadCloud(view.path);
    for (const auto& p : cloud.points)
      if (p.allFinite()) all.push_back(p);
  }
  return all;
}

}  // namespace objrec::eval
