// objrec-stereo: one stereo pair -> disparity (PFM) and, optionally, the organized cloud (PCD), for inspection,
// with the same library call (StereoPipeline::process) that the service makes for a stereo request.
//
//   objrec-stereo LEFT RIGHT --calib FILE [FILE2] [--matcher bm|sgbm|accurate|fast] --disparity OUT.pfm [--cloud OUT.pcd]
//                 [--config FILE] [--lr-check] [--wls] [--subpixel] [--roi x,y,w,h] [--print-config] [-v]
//
// --calib: a Middlebury 2014 calib.txt, a camera_info YAML with `left:` and `right:`, or two camera_info YAML
// files (left, then right). The disparity is float32 PFM in pixels of the rectified left image (d = x_left -
// x_right), +inf where there is none. The cloud is in metres in the left rectified camera frame, NaN where
// invalid. Exit codes: 0 ok, 2 bad input (image sizes, options), 3 missing file, 5 unreadable file, 6 bad
// calibration or config, 70 internal error.
#include "cli_common.hpp"

#include "objrec/cloud_io.hpp"
#include "objrec/error.hpp"
#include "objrec/stereo/pfm.hpp"
#include "objrec/stereo/pipeline.hpp"
#include "objrec/stereo/stereo_config.hpp"

#include <spdlog/spdlog.h>

#include <iostream>

int main(int argc, char** argv) {
  using namespace objrec;
  using namespace objrec::stereo;
  cli::setupLogging("objrec-stereo");
  CLI::App app{"objrec-stereo: a rectified-or-raw stereo pair -> disparity PFM (+ organized PCD cloud)"};
  std::string left, right, disparity_out, cloud_out, config, matcher, roi;
  std::vector<std::string> calib;
  bool lr = false, wls = false, subpixel = false, print_config = false, verbose = false;
  app.add_option("LEFT", left, "left image file");
  app.add_option("RIGHT", right, "right image file");
  app.add_option("--calib", calib, "calibration: Middlebury calib.txt, a left/right camera_info YAML, or two camera_info YAMLs")
      ->expected(1, 2);
  app.add_option("--matcher", matcher,
                 "bm (block matching, paper 003 Table I), sgbm (semi-global), accurate (census + SGM, hole filling) or fast "
                 "(the same at half resolution)")
      ->check(CLI::IsMember({"bm", "sgbm", "accurate", "fast"}));
  app.add_option("--disparity", disparity_out, "output disparity, float32 PFM [px], +inf = invalid");
  app.add_option("--cloud", cloud_out, "output organized cloud (.pcd or .ply), metres, left rectified frame");
  app.add_option("--config", config, "YAML with a `stereo:` section (see --print-config)");
  app.add_flag("--lr-check", lr, "left-right consistency check");
  app.add_flag("--wls", wls, "WLS disparity filter (fills holes, edge-aware)");
  app.add_flag("--subpixel", subpixel, "ZNCC sub-pixel re-fit");
  app.add_option("--roi", roi, "match only inside x,y,w,h of the rectified left image");
  app.add_flag("--print-config", print_config, "print the stereo settings (with --config applied) as documented YAML and exit");
  app.add_flag("-v,--verbose", verbose, "debug logging");
  app.footer(cli::exitCodeHelp());
  return cli::run(app, argc, argv, [&]() -> int {
    cli::setVerbose(verbose);
    StereoParams params = config.empty() ? StereoParams{} : loadStereoParams(config);
    if (matcher == "bm") params.matcher.algorithm = MatcherKind::BlockMatching;
    if (matcher == "sgbm") params.matcher.algorithm = MatcherKind::SemiGlobal;
    if (matcher == "accurate") params.matcher.algorithm = MatcherKind::Accurate;
    if (matcher == "fast") params.matcher.algorithm = MatcherKind::Fast;
    params.post.lr_check = params.post.lr_check || lr;
    params.post.wls = params.post.wls || wls;
    params.post.subpixel = params.post.subpixel || subpixel;
    if (!roi.empty()) {
      const auto v = cli::parseNumbers("--roi", roi, 4);
      params.roi.enabled = true;
      params.roi.x = int(v[0]); params.roi.y = int(v[1]); params.roi.width = int(v[2]); params.roi.height = int(v[3]);
    }
    validateStereoParams(params);
    if (print_config) {
      std::cout << stereoParamsToYaml(params, true);
      return 0;
    }
    if (left.empty() || right.empty()) throw Error(ErrorCode::InvalidInput, "give the LEFT and RIGHT image files");
    if (calib.empty()) throw Error(ErrorCode::InvalidInput, "--calib is required");
    if (disparity_out.empty() && cloud_out.empty()) throw Error(ErrorCode::InvalidInput, "give --disparity OUT.pfm and/or --cloud OUT.pcd");
    const StereoCalibration c = loadCalibrationFiles(calib[0], calib.size() > 1 ? calib[1] : "");
    if (c.ndisp > params.matcher.disparity_range + params.matcher.min_disparity)
      spdlog::warn("{}: ndisp = {} exceeds the searched range [{}, {}); far-right matches will be missed", c.source, c.ndisp,
                   params.matcher.min_disparity, params.matcher.min_disparity + params.matcher.disparity_range);
    StereoFrame f;
    try {
      f = processStereoFiles(left, right, c, params);
    } catch (const cv::Exception& e) {
      throw Error(ErrorCode::InvalidInput, std::string("OpenCV refused the input: ") + e.what());
    }
    if (!disparity_out.empty()) writePfm(disparity_out, f.disparity.value);
    if (!cloud_out.empty()) saveCloud(cloud_out, f.cloud);
    std::cout << "{\"width\": " << f.disparity.value.cols << ", \"height\": " << f.disparity.value.rows
              << ", \"matcher\": \"" << toString(params.matcher.algorithm) << "\", \"valid_share\": " << density(f.disparity.value)
              << ", \"finite_points\": " << countFinite(f.cloud.points) << ", \"rectify_ms\": " << f.times.rectify_ms
              << ", \"match_ms\": " << f.times.match_ms << ", \"post_ms\": " << f.times.post_ms
              << ", \"reproject_ms\": " << f.times.reproject_ms << ", \"total_ms\": " << f.times.total_ms << "}\n";
    return 0;
  });
}
