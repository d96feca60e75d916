// Image datasets (dataset-format.md, "Image datasets", plus SUIM's layout) and their scoring (seed 000 Tables 1-2).
#include "objrec/underwater/dataset.hpp"

#include "objrec/error.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace fs = std::filesystem;

namespace objrec::underwater {

namespace {

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

std::string groupOf(const std::string& id) {
  const auto slash = id.find('/');
  return slash == std::string::npos ? std::string() : id.substr(0, slash);
}

std::vector<ImageFrame> readObjectsCsv(const fs::path& dir) {
  std::ifstream in(dir / "objects.csv");
  std::string line;
  if (!std::getline(in, line)) throw Error(ErrorCode::InvalidInput, (dir / "objects.csv").string() + " is empty");
  const auto header = splitCsv(line);
  std::map<std::string, int> col;
  for (std::size_t i = 0; i < header.size(); ++i) col[header[i]] = int(i);
  for (const char* k : {"image", "instance", "x0", "y0", "x1", "y1"})
    if (!col.count(k)) throw Error(ErrorCode::InvalidInput, (dir / "objects.csv").string() + ": no '" + k + "' column");
  std::vector<ImageFrame> frames;
  std::map<std::string, std::size_t> index;
  int row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const auto c = splitCsv(line);
    if (c.size() < header.size() - 1) throw Error(ErrorCode::InvalidInput, "objects.csv row " + std::to_string(row) + ": too few columns");
    const std::string id = c[std::size_t(col["image"])];
    if (!index.count(id)) {
      ImageFrame f;
      f.id = id;
      f.group = groupOf(id);
      for (const char* ext : {".jpg", ".png", ".jpeg"})
        if (fs::exists(dir / (id + ext))) {
          f.image_path = (dir / (id + ext)).string();
          break;
        }
      if (f.image_path.empty()) throw Error(ErrorCode::NotFound, "frame '" + id + "' of objects.csv has no image in " + dir.string());
      if (fs::exists(dir / (id + ".mask.png"))) f.mask_paths.push_back((dir / (id + ".mask.png")).string());
      index[id] = frames.size();
      frames.push_back(f);
    }
    const std::string inst = c[std::size_t(col["instance"])];
    if (inst == "none") continue;
    try {
      const int x0 = std::stoi(c[std::size_t(col["x0"])]), y0 = std::stoi(c[std::size_t(col["y0"])]);
      const int x1 = std::stoi(c[std::size_t(col["x1"])]), y1 = std::stoi(c[std::size_t(col["y1"])]);
      auto& f = frames[index[id]];
      f.targets.push_back(cv::Rect(cv::Point(x0, y0), cv::Point(x1 + 1, y1 + 1)));  // inclusive -> exclusive
      f.instances.push_back(inst);
    } catch (const std::exception&) {
      throw Error(ErrorCode::InvalidInput, "objects.csv row " + std::to_string(row) + ": the box is not four integers");
    }
    // The optional true cylinder: all of cpx..cdz and radius filled, or the target has none.
    std::optional<CylinderTruth> cyl;
    const char* keys[] = {"cpx", "cpy", "cpz", "cdx", "cdy", "cdz", "radius"};
    double v[7];
    int filled = 0;
    for (int k = 0; k < 7; ++k) {
      const auto it = col.find(keys[k]);
      if (it == col.end() || std::size_t(it->second) >= c.size() || c[std::size_t(it->second)].empty()) continue;
      try {
        v[k] = std::stod(c[std::size_t(it->second)]);
      } catch (const std::exception&) {
        throw Error(ErrorCode::InvalidInput, "objects.csv row " + std::to_string(row) + ": '" + keys[k] + "' is not a number");
      }
      ++filled;
    }
    if (filled == 7) {
      CylinderTruth t;
      t.point = Eigen::Vector3d(v[0], v[1], v[2]);
      t.direction = Eigen::Vector3d(v[3], v[4], v[5]);
      t.radius = v[6];
      if (!(t.direction.norm() > 1e-9) || !(t.radius > 0))
        throw Error(ErrorCode::InvalidInput, "objects.csv row " + std::to_string(row) + ": the cylinder needs a non-zero axis and a positive radius");
      t.direction.normalize();
      const auto lc = col.find("length");
      if (lc != col.end() && std::size_t(lc->second) < c.size() && !c[std::size_t(lc->second)].empty()) {
        try {
          t.length = std::stod(c[std::size_t(lc->second)]);
        } catch (const std::exception&) {
          throw Error(ErrorCode::InvalidInput, "objects.csv row " + std::to_string(row) + ": 'length' is not a number");
        }
      }
      cyl = t;
    } else if (filled > 0) {
      throw Error(ErrorCode::InvalidInput, "objects.csv row " + std::to_string(row) +
                                               ": a cylinder needs all of cpx,cpy,cpz,cdx,cdy,cdz,radius (" + std::to_string(filled) + " of 7 given)");
    }
    frames[index[id]].cylinders.push_back(cyl);
  }
  return frames;
}

std::vector<ImageFrame> readSuim(const fs::path& dir) {
  std::vector<fs::path> images;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (e.path().extension() == ".jpg" && name.find('.') == name.rfind('.')) images.push_back(e.path());
  }
  std::sort(images.begin(), images.end());
  std::vector<ImageFrame> frames;
  for (const auto& img : images) {
    ImageFrame f;
    f.id = img.stem().string();
    f.image_path = img.string();
    f.suim = true;
    for (const char* m : {".RO.png", ".WR.png"})
      if (fs::exists(dir / (f.id + m))) f.mask_paths.push_back((dir / (f.id + m)).string());
    if (f.mask_paths.empty()) continue;
    const cv::Mat image = cv::imread(f.image_path, cv::IMREAD_COLOR);
    if (image.empty()) throw Error(ErrorCode::InvalidInput, f.image_path + " cannot be decoded");
    const cv::Mat truth = loadTargetMask(f, image.size());
    cv::Mat cc, stats, centroids;
    const int n = cv::connectedComponentsWithStats(truth == 255, cc, stats, centroids, 8, CV_32S);
    for (int i = 1; i < n; ++i)
      if (stats.at<int>(i, cv::CC_STAT_AREA) >= 0.002 * double(truth.total())) {
        f.targets.push_back(cv::Rect(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                                     stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT)));
        f.instances.push_back("man-made");
      }
    frames.push_back(f);
  }
  return frames;
}

}  // namespace

std::vector<ImageFrame> readImageDataset(const std::string& dir_name) {
  const fs::path dir(dir_name);
  if (!fs::is_directory(dir)) throw Error(ErrorCode::NotFound, "dataset folder '" + dir_name + "' does not exist");
  std::vector<ImageFrame> frames = fs::exists(dir / "objects.csv") ? readObjectsCsv(dir) : readSuim(dir);
  if (frames.empty()) throw Error(ErrorCode::InvalidInput, "dataset folder '" + dir_name + "' has no frames (no objects.csv, no SUIM masks)");
  return frames;
}

cv::Mat loadTargetMask(const ImageFrame& frame, cv::Size size) {
  if (frame.mask_paths.empty()) return cv::Mat();
  cv::Mat out = cv::Mat::zeros(size, CV_8UC1);
  for (const auto& p : frame.mask_paths) {
    cv::Mat m = cv::imread(p, cv::IMREAD_GRAYSCALE);
    if (m.empty()) throw Error(ErrorCode::InvalidInput, p + " cannot be decoded");
    if (m.size() != size)
      throw Error(ErrorCode::InvalidInput, p + " is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) + ", its image " +
                                               std::to_string(size.width) + "x" + std::to_string(size.height));
    if (frame.suim) m = m > 127;  // SUIM: 0/255, every annotated pixel a target
    out = cv::max(out, m);
  }
  return out;
}

double boxIoU(const cv::Rect& a, const cv::Rect& b) {
  const double inter = double((a & b).area());
  const double uni = double(a.area()) + double(b.area()) - inter;
  return uni > 0 ? inter / uni : 0.0;
}

FrameScore scoreFrame(const std::vector<cv::Rect>& targets, const std::vector<ScoredBox>& detections, const cv::Mat& truth,
                      const cv::Mat& detected, double min_iou) {
  FrameScore s;
  s.negative = targets.empty();
  std::vector<ScoredBox> dets = detections;
  std::stable_sort(dets.begin(), dets.end(), [](const ScoredBox& a, const ScoredBox& b) { return a.score > b.score; });
  std::vector<bool> used(targets.size(), false);
  for (const auto& d : dets) {
    int best = -1;
    double best_iou = 0;
    for (std::size_t t = 0; t < targets.size(); ++t) {
      const double iou = boxIoU(d.box, targets[t]);
      s.best_iou = std::max(s.best_iou, iou);
      if (!used[t] && iou >= min_iou && iou > best_iou) best = int(t), best_iou = iou;
    }
    if (best >= 0) {
      used[std::size_t(best)] = true;
      ++s.tp;
    } else {
      ++s.fp;
    }
  }
  s.fn = int(std::count(used.begin(), used.end(), false));
  s.tn = s.negative && dets.empty();
  if (!truth.empty()) {
    const cv::Mat det = detected.empty() ? cv::Mat::zeros(truth.size(), CV_8UC1) : (detected > 0);
    const cv::Mat target = truth == 255, other = truth == 128, background = truth == 0;
    s.px_tp = cv::countNonZero(det & target);
    s.px_fn = cv::countNonZero(~det & target);
    s.px_fp = cv::countNonZero(det & background);
    s.px_other = cv::countNonZero(det & other);
  }
  return s;
}

void ScoreSummary::add(const FrameScore& s) {
  ++frames;
  if (!s.negative) ++target_frames, iou_sum += s.best_iou, fp_on_targets += s.fp;
  tp += s.tp, fp += s.fp, fn += s.fn, tn += s.tn ? 1 : 0;
  px_tp += s.px_tp, px_fp += s.px_fp, px_fn += s.px_fn, px_other += s.px_other;
}

namespace {
double ratio(double a, double b) { return b > 0 ? a / b : 0.0; }
double fOf(double p, double r) { return p + r > 0 ? 2 * p * r / (p + r) : 0.0; }
}  // namespace

double ScoreSummary::precision() const { return ratio(tp, tp + fp); }
double ScoreSummary::recall() const { return ratio(tp, tp + fn); }
double ScoreSummary::f() const { return fOf(precision(), recall()); }
double ScoreSummary::precisionTargetsOnly() const { return ratio(tp, tp + fp_on_targets); }
double ScoreSummary::fTargetsOnly() const { return fOf(precisionTargetsOnly(), recall()); }
double ScoreSummary::pixelPrecision() const { return ratio(double(px_tp), double(px_tp + px_fp)); }
double ScoreSummary::pixelRecall() const { return ratio(double(px_tp), double(px_tp + px_fn)); }
double ScoreSummary::meanIoU() const { return ratio(iou_sum, target_frames); }

}  // namespace objrec::underwater
