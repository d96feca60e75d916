// camera_info YAML (camera_calibration_parsers layout) and Middlebury calib.txt, and what is derived from them.
#include "objrec/stereo/camera_info.hpp"

#include "objrec/error.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <regex>
#include <sstream>

namespace objrec::stereo {

namespace {

[[noreturn]] void configError(const std::string& message) { throw Error(ErrorCode::Config, message); }

std::string readText(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (!std::filesystem::exists(path)) throw Error(ErrorCode::NotFound, std::string(what) + " '" + path + "' does not exist");
    throw Error(ErrorCode::Io, std::string(what) + " '" + path + "' cannot be read");
  }
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  if (text.find('\0') != std::string::npos)
    throw Error(ErrorCode::Config, std::string(what) + " '" + path + "' is a binary file, not a camera_info YAML or calib.txt");
  return text;
}

// A {rows, cols, data} matrix node of camera_info YAML.
std::vector<double> readMatrix(const YAML::Node& root, const char* key, int rows, int cols, bool cols_free,
                               const std::string& source) {
  const YAML::Node n = root[key];
  if (!n) configError(source + ": missing '" + key + "'");
  YAML::Node data = n.IsMap() ? n["data"] : n;  // tolerate a bare list
  if (!data || !data.IsSequence()) configError(source + ": '" + key + "' has no 'data' list");
  std::vector<double> v;
  try {
    for (const auto& x : data) v.push_back(x.as<double>());
  } catch (const YAML::Exception&) {
    configError(source + ": '" + key + ".data' must be a list of numbers");
  }
  if (n.IsMap()) {
    try {
      const int r = n["rows"] ? n["rows"].as<int>() : rows;
      const int c = n["cols"] ? n["cols"].as<int>() : (cols_free ? int(v.size()) : cols);
      if (r != rows || (!cols_free && c != cols))
        configError(source + ": '" + key + "' must be " + std::to_string(rows) + "x" + std::to_string(cols) + ", not " +
                    std::to_string(r) + "x" + std::to_string(c));
      if (std::size_t(r) * std::size_t(c) != v.size())
        configError(source + ": '" + key + "' says " + std::to_string(r) + "x" + std::to_string(c) + " but has " +
                    std::to_string(v.size()) + " numbers");
    } catch (const YAML::Exception&) {
      configError(source + ": '" + key + "' rows/cols must be integers");
    }
  } else if (!cols_free && v.size() != std::size_t(rows * cols)) {
    configError(source + ": '" + key + "' must have " + std::to_string(rows * cols) + " numbers");
  }
  for (double x : v)
    if (!std::isfinite(x)) configError(source + ": '" + key + "' holds a non-finite number");
  return v;
}

CameraInfo fromYamlNode(const YAML::Node& root, const std::string& source) {
  if (!root || !root.IsMap()) configError(source + ": a camera_info must be a YAML mapping");
  CameraInfo info;
  try {
    if (!root["image_width"] || !root["image_height"]) configError(source + ": missing 'image_width' / 'image_height'");
    const long long w = root["image_width"].as<long long>(), h = root["image_height"].as<long long>();
    if (w <= 0 || h <= 0 || w > 100000 || h > 100000)
      configError(source + ": image size " + std::to_string(w) + "x" + std::to_string(h) + " is not usable");
    info.width = std::uint32_t(w);
    info.height = std::uint32_t(h);
    if (root["camera_name"] && !root["camera_name"].IsNull()) info.camera_name = root["camera_name"].as<std::string>();
    if (root["frame_id"] && !root["frame_id"].IsNull()) info.frame_id = root["frame_id"].as<std::string>();
    if (root["distortion_model"] && !root["distortion_model"].IsNull())
      info.distortion_model = root["distortion_model"].as<std::string>();
  } catch (const YAML::Exception& e) {
    configError(source + ": bad camera_info field: " + e.what());
  }
  const auto K = readMatrix(root, "camera_matrix", 3, 3, false, source);
  std::copy(K.begin(), K.end(), info.K.begin());
  if (root["distortion_coefficients"]) info.D = readMatrix(root, "distortion_coefficients", 1, 0, true, source);
  if (root["rectification_matrix"]) {
    const auto R = readMatrix(root, "rectification_matrix", 3, 3, false, source);
    std::copy(R.begin(), R.end(), info.R.begin());
  }
  if (root["projection_matrix"]) {
    const auto P = readMatrix(root, "projection_matrix", 3, 4, false, source);
    std::copy(P.begin(), P.end(), info.P.begin());
  } else {  // a mono calibration without P: P = [K | 0]
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) info.P[r * 4 + c] = info.K[r * 3 + c];
  }
  validateCameraInfo(info, source);
  return info;
}

std::string number(double v) {
  std::ostringstream s;
  s << std::setprecision(12) << v;
  return s.str();
}

void emitMatrix(std::ostream& out, const std::string& indent, const char* key, const double* v, int rows, int cols) {
  out << indent << key << ":\n" << indent << "  rows: " << rows << "\n" << indent << "  cols: " << cols << "\n"
      << indent << "  data: [";
  for (int i = 0; i < rows * cols; ++i) out << (i ? ", " : "") << number(v[i]);
  out << "]\n";
}

void emitCameraInfo(std::ostream& out, const CameraInfo& info, const std::string& indent) {
  out << indent << "image_width: " << info.width << "\n" << indent << "image_height: " << info.height << "\n";
  out << indent << "camera_name: " << (info.camera_name.empty() ? "camera" : info.camera_name) << "\n";
  if (!info.frame_id.empty()) out << indent << "frame_id: " << info.frame_id << "\n";
  emitMatrix(out, indent, "camera_matrix", info.K.data(), 3, 3);
  out << indent << "distortion_model: " << info.distortion_model << "\n";
  std::vector<double> D = info.D;
  if (D.empty()) D.assign(5, 0.0);
  emitMatrix(out, indent, "distortion_coefficients", D.data(), 1, int(D.size()));
  emitMatrix(out, indent, "rectification_matrix", info.R.data(), 3, 3);
  emitMatrix(out, indent, "projection_matrix", info.P.data(), 3, 4);
}

// "[ 1038.018 0 322.037 ; 0 1038.018 243.393 ; 0 0 1 ]" -> 9 numbers.
std::array<double, 9> parseMiddleburyMatrix(const std::string& value, const std::string& key, const std::string& source) {
  std::string s = value;
  const auto open = s.find('['), close = s.rfind(']');
  if (open == std::string::npos || close == std::string::npos || close < open)
    configError(source + ": '" + key + "' must be a bracketed 3x3 matrix like [f 0 cx; 0 f cy; 0 0 1]");
  s = s.substr(open + 1, close - open - 1);
  for (char& c : s)
    if (c == ';' || c == ',') c = ' ';
  std::istringstream in(s);
  std::array<double, 9> m{};
  int n = 0;
  std::string tok;
  while (in >> tok) {
    if (n == 9) configError(source + ": '" + key + "' has more than 9 numbers");
    try {
      std::size_t used = 0;
      m[std::size_t(n)] = std::stod(tok, &used);
      if (used != tok.size()) throw std::invalid_argument(tok);
    } catch (const std::exception&) {
      configError(source + ": '" + key + "' holds '" + tok + "', not a number");
    }
    ++n;
  }
  if (n != 9) configError(source + ": '" + key + "' has " + std::to_string(n) + " numbers, not 9");
  return m;
}

double parseNumber(const std::map<std::string, std::string>& kv, const std::string& key, const std::string& source,
                   bool required, double fallback) {
  const auto it = kv.find(key);
  if (it == kv.end()) {
    if (required) configError(source + ": missing '" + key + "='");
    return fallback;
  }
  try {
    std::size_t used = 0;
    const double v = std::stod(it->second, &used);
    std::string rest = it->second.substr(used);
    rest.erase(0, rest.find_first_not_of(" \t"));
    if (!rest.empty() || !std::isfinite(v)) throw std::invalid_argument(it->second);
    return v;
  } catch (const std::exception&) {
    configError(source + ": '" + key + "' = '" + it->second + "' is not a number");
  }
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n\f\v");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n\f\v");
  return s.substr(b, e - b + 1);
}

bool looksLikeMiddlebury(const std::string& text) {
  static const std::regex cam0(R"((^|\n)\s*cam0\s*=)");
  return std::regex_search(text, cam0);
}

}  // namespace

cv::Mat CameraInfo::Dmat() const {
  if (D.empty()) return cv::Mat();
  return cv::Mat(1, int(D.size()), CV_64F, const_cast<double*>(D.data())).clone();
}

bool CameraInfo::undistorted() const {
  for (double d : D)
    if (d != 0.0) return false;
  return true;
}

cv::Matx33d CameraInfo::rectifiedK() const {
  bool zero = true;
  for (double p : P) zero = zero && p == 0.0;
  if (zero) return Kmat();
  return cv::Matx33d(P[0], P[1], P[2], P[4], P[5], P[6], P[8], P[9], P[10]);
}

void validateCameraInfo(const CameraInfo& info, const std::string& what) {
  if (info.width == 0 || info.height == 0) configError(what + ": image size is 0");
  // NaN passes no comparison and infinity passes "> 0": each number is checked first, so that no pose, map or
  // cloud is computed from a camera that is not one.
  auto finite = [&](const char* field, const auto& values) {
    for (std::size_t i = 0; i < values.size(); ++i)
      if (!std::isfinite(values[i]))
        configError(what + ": " + field + " entry " + std::to_string(i) + " is " + number(values[i]) + ", not a finite number");
  };
  finite("camera_matrix", info.K);
  finite("distortion_coefficients", info.D);
  finite("rectification_matrix", info.R);
  finite("projection_matrix", info.P);
  if (!(info.K[0] > 0) || !(info.K[4] > 0)) configError(what + ": camera_matrix fx and fy must be positive");
  if (info.K[8] != 1.0) configError(what + ": camera_matrix must end in 1 (K[2][2] = " + number(info.K[8]) + ")");
  const auto& m = info.distortion_model;
  const std::size_t n = info.D.size();
  if (m == "plumb_bob" || m == "rational_polynomial") {
    if (!(n == 0 || n == 4 || n == 5 || n == 8 || n == 12 || n == 14))
      configError(what + ": " + m + " needs 4, 5, 8, 12 or 14 distortion coefficients, not " + std::to_string(n));
  } else if (m == "equidistant" || m == "fisheye") {
    configError(what + ": distortion model '" + m + "' (fisheye) is not supported; calibrate with plumb_bob");
  } else if (!(m.empty() && n == 0)) {
    configError(what + ": unknown distortion model '" + m + "' (use plumb_bob or rational_polynomial)");
  }
  const cv::Matx33d R = info.Rmat();
  const double err = cv::norm(R * R.t() - cv::Matx33d::eye());
  if (!(err < 1e-3) || !(std::abs(cv::determinant(R) - 1.0) < 1e-3))
    configError(what + ": rectification_matrix is not a rotation");
  const cv::Matx33d Kr = info.rectifiedK();
  if (!(Kr(0, 0) > 0) || !(Kr(1, 1) > 0)) configError(what + ": projection_matrix fx and fy must be positive");
}

void validateStereoCalibration(const StereoCalibration& c) {
  const std::string src = c.source.empty() ? "stereo calibration" : c.source;
  validateCameraInfo(c.left, src + " (left)");
  validateCameraInfo(c.right, src + " (right)");
  if (c.left.width != c.right.width || c.left.height != c.right.height)
    configError(src + ": left is " + std::to_string(c.left.width) + "x" + std::to_string(c.left.height) + " but right is " +
                std::to_string(c.right.width) + "x" + std::to_string(c.right.height));
  const cv::Matx33d Kl = c.left.rectifiedK(), Kr = c.right.rectifiedK();
  auto close = [](double a, double b) { return std::abs(a - b) <= 1e-6 * std::max(1.0, std::abs(a)) + 1e-3; };
  if (!close(Kl(0, 0), Kr(0, 0)) || !close(Kl(1, 1), Kr(1, 1)) || !close(Kl(1, 2), Kr(1, 2)))
    configError(src + ": the projection matrices are not those of a rectified pair (fx, fy and cy must agree)");
  if (c.right.P[3] == 0.0)
    configError(src + ": right projection_matrix has P[0][3] = 0: no baseline (is it the left camera twice?)");
  if (c.left.P[3] != 0.0 && std::abs(c.left.P[3]) >= std::abs(c.right.P[3]))
    configError(src + ": left projection_matrix has a translation; the left camera must be the reference");
}

double baselineMetres(const StereoCalibration& c) { return -(c.right.P[3] - c.left.P[3]) / c.right.P[0]; }

cv::Matx44d disparityToDepthQ(const StereoCalibration& c) {
  // OpenCV stereoRectify's Q (W = (d + cx_r - cx) / B > 0), generalised to fx != fy like image_geometry's:
  // Z = fx B / (d + cx_r - cx), X = (u - cx) Z / fx, Y = (v - cy) Z / fy.
  const cv::Matx33d K = c.left.rectifiedK();
  const double fx = K(0, 0), fy = K(1, 1), cx = K(0, 2), cy = K(1, 2);
  const double cx_r = c.right.rectifiedK()(0, 2);
  const double B = baselineMetres(c);
  cv::Matx44d Q = cv::Matx44d::zeros();
  Q(0, 0) = 1.0;
  Q(0, 3) = -cx;
  Q(1, 1) = fx / fy;
  Q(1, 3) = -cy * fx / fy;
  Q(2, 3) = fx;
  Q(3, 2) = 1.0 / B;
  Q(3, 3) = (cx_r - cx) / B;
  return Q;
}

CameraInfo parseCameraInfoYaml(const std::string& yaml, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    configError(source + ": not valid YAML: " + e.what());
  }
  return fromYamlNode(root, source);
}

std::string cameraInfoToYaml(const CameraInfo& info) {
  std::ostringstream out;
  emitCameraInfo(out, info, "");
  return out.str();
}

std::string stereoCalibrationToYaml(const StereoCalibration& calib) {
  std::ostringstream out;
  out << "# stereo calibration: two ROS camera_info documents (camera_calibration_parsers layout)\nleft:\n";
  emitCameraInfo(out, calib.left, "  ");
  out << "right:\n";
  emitCameraInfo(out, calib.right, "  ");
  return out.str();
}

CameraInfo loadCameraInfo(const std::string& path) { return parseCameraInfoYaml(readText(path, "camera_info file"), path); }

void saveCameraInfo(const std::string& path, const CameraInfo& info) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw Error(ErrorCode::Io, "cannot write camera_info file '" + path + "'");
  out << cameraInfoToYaml(info);
  if (!out.flush()) throw Error(ErrorCode::Io, "cannot write camera_info file '" + path + "'");
}

StereoCalibration parseMiddleburyCalib(const std::string& text, const std::string& source) {
  // key=value lines; values may span brackets; whitespace anywhere.
  std::map<std::string, std::string> kv;
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    line = trim(line);
    if (line.empty() || line[0] == '#') continue;
    const auto eq = line.find('=');
    if (eq == std::string::npos)
      configError(source + ": line " + std::to_string(lineno) + " '" + line + "' is not key=value");
    const std::string key = trim(line.substr(0, eq));
    if (key.empty()) configError(source + ": line " + std::to_string(lineno) + " has no key");
    kv[key] = trim(line.substr(eq + 1));
  }
  for (const char* key : {"cam0", "cam1"})
    if (!kv.count(key)) configError(source + ": missing '" + std::string(key) + "=' (not a Middlebury calib.txt?)");
  const auto K0 = parseMiddleburyMatrix(kv["cam0"], "cam0", source);
  const auto K1 = parseMiddleburyMatrix(kv["cam1"], "cam1", source);
  const double baseline_mm = parseNumber(kv, "baseline", source, true, 0);
  if (!(baseline_mm > 0)) configError(source + ": 'baseline' must be positive (millimetres)");
  const double width = parseNumber(kv, "width", source, true, 0), height = parseNumber(kv, "height", source, true, 0);
  // Bounded like camera_info YAML's image size (and before the casts to integers below, which would be undefined
  // for values out of range).
  if (!(width >= 1 && height >= 1 && width <= 100000 && height <= 100000 && width == std::floor(width) &&
        height == std::floor(height)))
    configError(source + ": 'width' and 'height' must be integers from 1 to 100000");
  const double doffs = parseNumber(kv, "doffs", source, false, K1[2] - K0[2]);
  const double ndisp = parseNumber(kv, "ndisp", source, false, 0);
  if (!(ndisp >= 0 && ndisp <= 100000)) configError(source + ": 'ndisp' = " + number(ndisp) + " must be from 0 to 100000");
  if (std::abs(doffs - (K1[2] - K0[2])) > 0.01)
    configError(source + ": 'doffs' = " + number(doffs) + " disagrees with cam1's cx - cam0's cx = " + number(K1[2] - K0[2]));

  StereoCalibration c;
  c.source = source;
  c.doffs = doffs;
  c.ndisp = int(ndisp);
  const double B = baseline_mm / 1000.0;
  auto fill = [&](CameraInfo& info, const std::array<double, 9>& K, double tx, const char* name) {
    info.camera_name = name;
    info.frame_id = name;
    info.width = std::uint32_t(width);
    info.height = std::uint32_t(height);
    info.K = K;
    info.D.clear();
    info.distortion_model = "plumb_bob";
    info.P = {K[0], K[1], K[2], tx, K[3], K[4], K[5], 0, K[6], K[7], K[8], 0};
  };
  fill(c.left, K0, 0.0, "cam0");
  fill(c.right, K1, -K1[0] * B, "cam1");
  validateStereoCalibration(c);
  return c;
}

StereoCalibration loadStereoCalibration(const std::string& path) {
  const std::string text = readText(path, "calibration file");
  if (looksLikeMiddlebury(text)) return parseMiddleburyCalib(text, path);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    configError(path + ": neither a Middlebury calib.txt (no 'cam0=') nor valid YAML: " + e.what());
  }
  if (!root.IsMap() || !root["left"] || !root["right"])
    configError(path + ": a stereo calibration file needs 'left:' and 'right:' camera_info mappings (or give two files)");
  StereoCalibration c;
  c.source = path;
  c.left = fromYamlNode(root["left"], path + " (left)");
  c.right = fromYamlNode(root["right"], path + " (right)");
  validateStereoCalibration(c);
  return c;
}

StereoCalibration loadStereoCalibration(const std::string& left_path, const std::string& right_path) {
  StereoCalibration c;
  c.source = left_path + " + " + right_path;
  c.left = loadCameraInfo(left_path);
  c.right = loadCameraInfo(right_path);
  validateStereoCalibration(c);
  return c;
}

}  // namespace objrec::stereo
