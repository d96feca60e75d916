// Portable float maps (PFM), the format of Middlebury's disparity maps: "Pf\n<w> <h>\n<scale>\n" then
// float32 rows from the bottom row to the top, little-endian when scale < 0.
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace objrec::stereo {

/// Writes a one-channel float image as little-endian PFM (rows bottom to top, as the format wants).
/// Error(InvalidInput) for a non-CV_32FC1 or empty image, Error(Io) when the file cannot be written.
void writePfm(const std::string& path, const cv::Mat& image);

/// Reads a one-channel ("Pf") PFM of either endianness, top row first in the result.
/// Error(NotFound) missing file, Error(Io) unreadable or truncated, Error(InvalidInput) not a grey PFM.
cv::Mat1f readPfm(const std::string& path);

}  // namespace objrec::stereo
