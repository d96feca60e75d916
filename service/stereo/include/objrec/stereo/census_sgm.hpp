// objrec's own matcher for the `accurate` and `fast` modes (issue 14): a census-transform cost (robust to the
// exposure and lighting differences between the two cameras), semi-global aggregation, a left-right check from
// the same cost volume, sub-pixel refinement, speckle removal and hole filling that respects depth edges.
// Deterministic: no threads, no randomness.
#pragma once

#include "objrec/stereo/params.hpp"

#include <opencv2/core.hpp>

namespace objrec::stereo {

/// Disparity of a rectified grey 8-bit pair in pixels (+inf = none) over [min_disparity, min_disparity + range),
/// and a per-pixel confidence in [0, 1] (0 where there is no disparity or it was filled in).
struct CensusSgmResult {
  cv::Mat1f disparity;
  cv::Mat1f confidence;
};

/// Throws Error(Config) naming the first bad field (`prefix` + field name).
void checkCensusSgmParams(const CensusSgmParams& p, const std::string& prefix);

/// `left`, `right`: CV_8UC1 of the same size. `guide`: the left image for the edge-aware hole filling (BGR or
/// grey 8-bit, same size; empty = `left`).
CensusSgmResult censusSgm(const cv::Mat& left, const cv::Mat& right, const cv::Mat& guide, int min_disparity, int range,
                          const CensusSgmParams& p);

}  // namespace objrec::stereo
