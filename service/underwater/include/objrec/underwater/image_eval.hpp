// Scoring an image dataset folder (dataset-format.md, "Image datasets") with the underwater detectors: the one
// implementation behind `objrec-underwater eval` and `objrec-eval --images`. Per frame: the detections, their
// object-level and pixel scores (seed Tables 1-2), the stage times; optionally the same frame at every
// threshold of a sigma_th sweep (seed Figures 8-9) and the mono distance of each cylinder target with a known
// pose (seed Table 3).
#pragma once

#include "objrec/underwater/dataset.hpp"
#include "objrec/underwater/frame.hpp"
#include "objrec/underwater/params.hpp"

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace objrec::underwater {

struct ImageEvalOptions {
  DetectorKind detector = DetectorKind::Shape;
  double min_iou = 0.5;             ///< a detection is a true positive at this box IoU with a target
  std::vector<double> sigma_sweep;  ///< ROI_shape only: also score every frame at each of these sigma_th (empty: none)
  /// With a camera: the mono distance (eq. 5) of each target that has a cylinder pose in objects.csv, from the
  /// detection matched to it (radius from objects.csv, the size an enrolled primitive would give).
  std::optional<DatasetCamera> camera;
  /// Called after each frame's detection, untimed, with the frame, its image, its target mask (loadTargetMask) and
  /// what the detector gave: work that needs more than this library (objrec-eval's stereo Table 4) joins here
  /// without a second detection run.
  std::function<void(const ImageFrame& frame, const cv::Mat& image, const cv::Mat& truth, const FrameOutput& out)> on_frame;
};

/// One cylinder target's mono distance against its truth.
struct MonoDistance {
  std::string image;
  int target = 0;             ///< index of the target in its frame
  double true_distance = 0;   ///< [m] camera centre to the true axis
  bool detected = false;      ///< a detection matched the target (IoU >= min_iou)
  bool valid = false;         ///< the pose is valid
  double distance = 0;        ///< [m] eq. 5's, when valid
  std::string reason;         ///< why no distance
};

struct FrameEval {
  std::string id, group;
  std::vector<ScoredBox> detections;  ///< in the detector's order (the predictions' instance index)
  FrameScore score;
  int targets = 0;
  double ms_enhance = 0, ms_detect = 0;
  std::vector<FrameScore> sweep;      ///< one per sigma_sweep value
};

struct ImageEvalResult {
  std::vector<FrameEval> frames;
  ScoreSummary total;
  std::map<std::string, ScoreSummary> groups;  ///< by ImageFrame::group ("" = top level)
  std::vector<double> sigma;                   ///< the sweep's thresholds
  std::vector<ScoreSummary> sweep;             ///< totals at each threshold
  std::vector<MonoDistance> distances;         ///< every cylinder target with a pose (when a camera was given)
};

/// Runs and scores every frame. The image and mask checks of frame.hpp apply (a mask or camera of another size
/// than its image: Error(InvalidInput) naming both); `params.exclusion_mask` is read once per frame size.
ImageEvalResult evaluateImageDataset(const std::vector<ImageFrame>& frames, const UnderwaterParams& params, const ImageEvalOptions& options);

/// The predictions CSV `image,instance,x0,y0,x1,y1,score`: one row per detection (the box inclusive, in pixels
/// of the input image), one `none` row with empty box columns for a frame without one. Error(Io) when it cannot
/// be written.
void writeImagePredictions(const std::string& path, const ImageEvalResult& result);

/// Mean, population standard deviation, median and the p-quantile (nearest rank) of `v` (0 for an empty v).
double meanOf(const std::vector<double>& v);
double stdOf(const std::vector<double>& v);
double quantileOf(std::vector<double> v, double q);

}  // namespace objrec::underwater
