// PFM reading and writing (Middlebury's disparity format).
#include "objrec/stereo/pfm.hpp"

#include "objrec/error.hpp"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace objrec::stereo {

void writePfm(const std::string& path, const cv::Mat& image) {
  if (image.empty() || image.type() != CV_32FC1)
    throw Error(ErrorCode::InvalidInput, "writePfm: '" + path + "' needs a non-empty one-channel float image");
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw Error(ErrorCode::Io, "cannot write PFM file '" + path + "'");
  out << "Pf\n" << image.cols << " " << image.rows << "\n-1\n";  // negative scale: little-endian
  for (int r = image.rows - 1; r >= 0; --r) out.write(image.ptr<char>(r), std::streamsize(image.cols) * 4);
  if (!out.flush()) throw Error(ErrorCode::Io, "cannot write PFM file '" + path + "' (disk full?)");
}

cv::Mat1f readPfm(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (!std::filesystem::exists(path)) throw Error(ErrorCode::NotFound, "PFM file '" + path + "' does not exist");
    throw Error(ErrorCode::Io, "PFM file '" + path + "' cannot be read");
  }
  std::string magic;
  long long w = 0, h = 0;
  double scale = 0;
  in >> magic >> w >> h >> scale;
  if (!in || (magic != "Pf" && magic != "PF"))
    throw Error(ErrorCode::InvalidInput, "'" + path + "' is not a PFM file (no 'Pf' header)");
  if (magic == "PF") throw Error(ErrorCode::InvalidInput, "'" + path + "' is a colour PFM; a one-channel 'Pf' is needed");
  if (w <= 0 || h <= 0 || w > 100000 || h > 100000 || scale == 0)
    throw Error(ErrorCode::InvalidInput, "'" + path + "' has a bad PFM header");
  in.get();  // the single whitespace after the scale
  cv::Mat1f m(static_cast<int>(h), static_cast<int>(w));
  const bool swap = scale > 0;  // positive scale: big-endian
  for (int r = int(h) - 1; r >= 0; --r) {
    in.read(reinterpret_cast<char*>(m.ptr<float>(r)), std::streamsize(w) * 4);
    if (!in) throw Error(ErrorCode::Io, "PFM file '" + path + "' is truncated");
    if (swap) {
      auto* p = m.ptr<unsigned char>(r);
      for (long long i = 0; i < w; ++i) {
        std::swap(p[4 * i], p[4 * i + 3]);
        std::swap(p[4 * i + 1], p[4 * i + 2]);
      }
    }
  }
  return m;
}

}  // namespace objrec::stereo
