// objrec-calibrate: chessboard image pairs -> the two cameras' camera_info YAML (ROS camera_calibration_parsers
// format, as stereo_image_proc and objrec-stereo read it), with the RMS reprojection error.
//
//   objrec-calibrate (--left L1 L2 ... --right R1 R2 ... | --left-dir DIR --right-dir DIR)
//                    --pattern COLSxROWS --square METRES --out-dir DIR [--alpha A] [--k3] [--min-pairs N]
//
// --pattern counts inner corners (a board of 10x7 squares has 9x6). Folders pair their images in name order.
// Writes DIR/left.yaml, DIR/right.yaml and DIR/stereo.yaml (both, under left:/right:, for objrec-stereo --calib).
// Every pair whose board is not found in both images is named on stderr and left out.
// Exit codes: 0 ok, 2 too few usable pairs / bad options, 3 missing file, 5 unreadable or unwritable file.
#include "cli_common.hpp"

#include "objrec/error.hpp"
#include "objrec/stereo/calibration.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

namespace fs = std::filesystem;

namespace {
std::vector<std::string> listImages(const std::string& dir) {
  if (!fs::is_directory(dir)) throw objrec::Error(objrec::ErrorCode::NotFound, "folder '" + dir + "' does not exist");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".pgm" || ext == ".ppm" || ext == ".tif" || ext == ".tiff")
      files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw objrec::Error(objrec::ErrorCode::NotFound, "folder '" + dir + "' holds no images");
  return files;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace objrec;
  using namespace objrec::stereo;
  cli::setupLogging("objrec-calibrate");
  CLI::App app{"objrec-calibrate: stereo calibration from chessboard image pairs -> camera_info YAML"};
  std::vector<std::string> left, right;
  std::string left_dir, right_dir, pattern = "9x6", out_dir;
  double square = 0.025, alpha = 0.0;
  bool k3 = false, verbose = false;
  int min_pairs = 3;
  app.add_option("--left", left, "left images, in pair order");
  app.add_option("--right", right, "right images, in pair order");
  app.add_option("--left-dir", left_dir, "folder of left images (paired by name order)");
  app.add_option("--right-dir", right_dir, "folder of right images");
  app.add_option("--pattern", pattern, "inner corners COLSxROWS, e.g. 9x6")->capture_default_str();
  app.add_option("--square", square, "square side [m]")->capture_default_str();
  app.add_option("--out-dir", out_dir, "where left.yaml, right.yaml and stereo.yaml go")->required();
  app.add_option("--alpha", alpha, "stereoRectify alpha: 0 valid pixels only .. 1 all pixels")->capture_default_str();
  app.add_flag("--k3", k3, "also estimate the k3 radial coefficient");
  app.add_option("--min-pairs", min_pairs, "fewer usable pairs is an error")->capture_default_str();
  app.add_flag("-v,--verbose", verbose, "debug logging");
  app.footer(cli::exitCodeHelp());
  return cli::run(app, argc, argv, [&]() -> int {
    cli::setVerbose(verbose);
    ChessboardParams p;
    int cols = 0, rows = 0;
    char x = 0, extra = 0;
    if (std::sscanf(pattern.c_str(), "%d%c%d%c", &cols, &x, &rows, &extra) != 3 || (x != 'x' && x != 'X') || cols < 2 || rows < 2)
      throw Error(ErrorCode::InvalidInput, "--pattern '" + pattern + "' must be COLSxROWS inner corners, e.g. 9x6");
    p.pattern = cv::Size(cols, rows);
    p.square_size = square;
    p.alpha = alpha;
    p.fix_k3 = !k3;
    p.min_pairs = min_pairs;
    if (!left_dir.empty() || !right_dir.empty()) {
      if (left_dir.empty() || right_dir.empty()) throw Error(ErrorCode::InvalidInput, "give both --left-dir and --right-dir");
      left = listImages(left_dir);
      right = listImages(right_dir);
    }
    if (left.empty()) throw Error(ErrorCode::InvalidInput, "give the image pairs: --left/--right files or --left-dir/--right-dir");
    StereoCalibrationResult r;
    try {
      r = calibrateStereoFiles(left, right, p);
    } catch (const cv::Exception& e) {
      throw Error(ErrorCode::InvalidInput, std::string("calibration failed in OpenCV: ") + e.what());
    }
    for (const auto& s : r.skipped) spdlog::warn("skipped {}: {}", s.name, s.reason);
    fs::create_directories(out_dir);
    saveCameraInfo((fs::path(out_dir) / "left.yaml").string(), r.calibration.left);
    saveCameraInfo((fs::path(out_dir) / "right.yaml").string(), r.calibration.right);
    {
      const std::string path = (fs::path(out_dir) / "stereo.yaml").string();
      std::ofstream out(path);
      out << stereoCalibrationToYaml(r.calibration);
      if (!out.flush()) throw Error(ErrorCode::Io, "cannot write '" + path + "'");
    }
    std::printf("pairs used: %zu of %zu (skipped %zu)\n", r.used.size(), left.size(), r.skipped.size());
    std::printf("rms reprojection error: %.4f px (stereo), %.4f / %.4f px (left / right alone)\n", r.rms_px, r.left_rms_px, r.right_rms_px);
    std::printf("baseline: %.6f m, fx: %.3f / %.3f px\n", r.baseline_m, r.calibration.left.K[0], r.calibration.right.K[0]);
    std::printf("wrote %s/left.yaml, right.yaml, stereo.yaml\n", out_dir.c_str());
    return 0;
  });
}
