// Input checks shared by the pipeline's functions: an error naming the function and the problem.
#pragma once

#include "objrec/error.hpp"

#include <opencv2/core.hpp>

#include <string>

namespace objrec::underwater {

inline std::string describeType(const cv::Mat& m) {
  return std::to_string(CV_MAT_DEPTH(m.type()) == CV_8U ? 8 : CV_ELEM_SIZE1(m.type()) * 8) + "-bit, " +
         std::to_string(m.channels()) + " channel(s)";
}

/// Throws Error(InvalidInput) unless `img` is a non-empty 8-bit 3-channel (BGR) image.
inline void requireBgr(const cv::Mat& img, const char* who) {
  if (img.empty()) throw Error(ErrorCode::InvalidInput, std::string(who) + ": the image is empty");
  if (img.type() != CV_8UC3)
    throw Error(ErrorCode::InvalidInput, std::string(who) + ": needs an 8-bit 3-channel BGR image, got " + describeType(img));
}

}  // namespace objrec::underwater
