// Image-edge helpers shared by the mono poses (cylinder and box): both move a contour line onto the image's
// strongest edge nearby.
#pragma once

#include <opencv2/imgproc.hpp>

#include <cmath>

namespace objrec::underwater {

/// Sobel gradient magnitude (CV_32F) of a BGR or grey image.
inline cv::Mat gradientMagnitude(const cv::Mat& image) {
  cv::Mat grey, gx, gy, mag;
  if (image.channels() == 3) cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else grey = image;
  cv::Sobel(grey, gx, CV_32F, 1, 0, 3);
  cv::Sobel(grey, gy, CV_32F, 0, 1, 3);
  cv::magnitude(gx, gy, mag);
  return mag;
}

/// Bilinear sample of a CV_32F image (0 outside).
inline float sampleBilinear(const cv::Mat& m, cv::Point2f q) {
  const int x = int(std::floor(q.x)), y = int(std::floor(q.y));
  if (x < 0 || y < 0 || x + 1 >= m.cols || y + 1 >= m.rows) return 0.f;
  const float fx = q.x - float(x), fy = q.y - float(y);
  return (1 - fy) * ((1 - fx) * m.at<float>(y, x) + fx * m.at<float>(y, x + 1)) +
         fy * ((1 - fx) * m.at<float>(y + 1, x) + fx * m.at<float>(y + 1, x + 1));
}

}  // namespace objrec::underwater
