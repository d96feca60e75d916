// One underwater frame from file to detections (frame.hpp).
#include "objrec/underwater/frame.hpp"

#include "objrec/error.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace objrec::underwater {

namespace {
using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }
std::string sizeText(cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }
}  // namespace

const char* toString(DetectorKind d) {
  switch (d) {
    case DetectorKind::Shape: return "shape";
    case DetectorKind::Area: return "area";
    case DetectorKind::Colour: return "colour";
  }
  return "?";
}

DetectorKind parseDetector(const std::string& name) {
  for (DetectorKind d : {DetectorKind::Shape, DetectorKind::Area, DetectorKind::Colour})
    if (name == toString(d)) return d;
  throw Error(ErrorCode::InvalidInput, "unknown detector '" + name + "': shape, area or colour");
}

cv::Mat readColourImage(const std::string& path) {
  if (!std::filesystem::exists(path)) throw Error(ErrorCode::NotFound, "image '" + path + "' does not exist");
  std::ifstream f(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (bytes.size() >= 2 && uchar(bytes[0]) == 0xFF && uchar(bytes[1]) == 0xD8) {
    const std::size_t tail = bytes.find_last_not_of('\0');
    if (tail == std::string::npos || tail < 1 || uchar(bytes[tail - 1]) != 0xFF || uchar(bytes[tail]) != 0xD9)
      throw Error(ErrorCode::InvalidInput, "image '" + path + "' is a truncated JPEG (no end-of-image marker)");
  }
  cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
  if (img.empty()) throw Error(ErrorCode::InvalidInput, "image '" + path + "' cannot be decoded (empty, truncated or not an image)");
  return img;
}

cv::Mat readMaskImage(const std::string& path, cv::Size size, const std::string& what) {
  if (!std::filesystem::exists(path)) throw Error(ErrorCode::NotFound, what + " '" + path + "' does not exist");
  cv::Mat m = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (m.empty()) throw Error(ErrorCode::InvalidInput, what + " '" + path + "' cannot be decoded");
  if (m.size() != size)
    throw Error(ErrorCode::InvalidInput, what + " '" + path + "' is " + sizeText(m.size()) + ", the image " + sizeText(size));
  return m > 127;
}

std::vector<Detection> componentsAsDetections(const cv::Mat& roi, double min_area) {
  std::vector<Detection> out;
  cv::Mat cc, stats, centroids;
  const int n = cv::connectedComponentsWithStats(roi, cc, stats, centroids, 8, CV_32S);
  for (int i = 1; i < n; ++i) {
    const int area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (area < min_area * double(roi.total())) continue;
    Detection d;
    d.mask = cc == i;
    d.box = cv::Rect(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP), stats.at<int>(i, cv::CC_STAT_WIDTH),
                     stats.at<int>(i, cv::CC_STAT_HEIGHT));
    d.area = area;
    d.score = 1.0;
    d.valid = true;
    out.push_back(std::move(d));
  }
  return out;
}

FrameOutput detectFrame(const cv::Mat& image, const UnderwaterParams& p, DetectorKind detector, const cv::Mat& exclusion) {
  if (image.cols < kMinImageSide || image.rows < kMinImageSide)
    throw Error(ErrorCode::InvalidInput, "the image is " + sizeText(image.size()) + ": the detectors need at least " +
                                             std::to_string(kMinImageSide) + "x" + std::to_string(kMinImageSide) + " pixels");
  FrameOutput out;
  try {
    auto t0 = Clock::now();
    const cv::Mat enhanced = enhance(image, p.enhance);  // seed 3.1
    out.ms_enhance = msSince(t0);
    t0 = Clock::now();
    if (detector == DetectorKind::Shape) {
      out.detections = roiShape(enhanced, p.shape, exclusion).detections;
    } else {
      const cv::Mat roi = detector == DetectorKind::Area ? roiArea(enhanced, p.area) : roiColour(enhanced, p.colour);
      out.detections = componentsAsDetections(roi, p.shape.min_area);
    }
    out.ms_detect = msSince(t0);
  } catch (const cv::Exception& e) {
    throw Error(ErrorCode::InvalidInput, std::string("OpenCV refused the input: ") + e.what());
  }
  out.mask = cv::Mat::zeros(image.size(), CV_8UC1);
  for (const auto& d : out.detections) out.mask |= d.mask;
  return out;
}

CylinderPose cylinderPoseOf(const Detection& d, const cv::Mat& image, const Eigen::Matrix3d& K, const MonoCylinderParams& p) {
  const auto lines = cylinderContourLines(d, image);
  if (!lines) {
    CylinderPose pose;
    pose.reason = "no two contour lines along the dominant direction";
    return pose;
  }
  return monoCylinderPose(lines->first, lines->second, K, p);
}

BoxPose boxPoseOf(const Detection& d, const cv::Mat& image, const Eigen::Matrix3d& K, const Eigen::Vector3d& sides,
                  std::optional<std::vector<cv::Point2d>>* corners_out) {
  const auto corners = boxSilhouetteCorners(d, image);
  if (corners_out) *corners_out = corners;
  if (!corners) {
    BoxPose pose;
    pose.reason = "the silhouette does not simplify to 4 or 6 corners";
    return pose;
  }
  return monoBoxPose(*corners, K, sides);
}

std::vector<int> maskToRle(const cv::Mat& mask) {
  std::vector<int> counts;
  int run = 0;
  bool inside = false;
  for (int x = 0; x < mask.cols; ++x)
    for (int y = 0; y < mask.rows; ++y) {
      const bool v = mask.at<uchar>(y, x) != 0;
      if (v != inside) {
        counts.push_back(run);
        run = 0;
        inside = v;
      }
      ++run;
    }
  counts.push_back(run);
  return counts;
}

cv::Mat rleToMask(const std::vector<int>& counts, cv::Size size) {
  cv::Mat m = cv::Mat::zeros(size, CV_8UC1);
  long long at = 0, total = 0;
  for (int c : counts) {
    if (c < 0) throw Error(ErrorCode::InvalidInput, "run-length code: a negative count");
    total += c;
  }
  if (total != (long long)size.area())
    throw Error(ErrorCode::InvalidInput, "run-length code covers " + std::to_string(total) + " pixels, the mask " + sizeText(size) + " has " +
                                             std::to_string(size.area()));
  for (std::size_t i = 0; i < counts.size(); ++i) {
    if (i % 2 == 1)
      for (long long k = at; k < at + counts[i]; ++k) m.at<uchar>(int(k % size.height), int(k / size.height)) = 255;
    at += counts[i];
  }
  return m;
}

cv::Mat drawDetections(const cv::Mat& image, const std::vector<Detection>& detections) {
  static const cv::Scalar kColours[] = {{0, 215, 255}, {255, 144, 30}, {60, 20, 220}, {50, 205, 50}, {238, 130, 238}, {0, 140, 255}};
  cv::Mat out = image.clone();
  for (std::size_t i = 0; i < detections.size(); ++i) {
    const Detection& d = detections[i];
    const cv::Scalar c = kColours[i % 6];
    if (!d.mask.empty() && d.mask.size() == out.size()) {
      cv::Mat tint(out.size(), out.type(), c);
      cv::Mat blend;
      cv::addWeighted(out, 0.55, tint, 0.45, 0, blend);
      blend.copyTo(out, d.mask);
      std::vector<std::vector<cv::Point>> contours;
      cv::findContours(d.mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
      cv::drawContours(out, contours, -1, c, 2, cv::LINE_AA);
    }
    cv::rectangle(out, d.box, cv::Scalar(255, 255, 255), 1);
    char label[64];
    std::snprintf(label, sizeof label, "#%zu %.2f", i, d.score);
    const cv::Point at(d.box.x, std::max(14, d.box.y - 4));
    cv::putText(out, label, at, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
    cv::putText(out, label, at, cv::FONT_HERSHEY_SIMPLEX, 0.5, c, 1, cv::LINE_AA);
  }
  return out;
}

}  // namespace objrec::underwater
