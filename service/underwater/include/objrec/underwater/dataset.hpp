// Image datasets for 2-D detection (../shared/docs/dataset-format.md, "Image datasets") and their scoring as in
// seed 000's Tables 1 and 2. Also reads SUIM's layout (`<name>.jpg` with `<name>.RO.png` / `<name>.WR.png`
// 0/255 masks of robots and wrecks) when a folder has no objects.csv.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

namespace objrec::underwater {

/// A target's true cylinder (objects.csv's optional columns cpx,cpy,cpz,cdx,cdy,cdz,radius[,length]).
struct CylinderTruth {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();       ///< [m] on the axis, camera frame
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  ///< unit
  double radius = 0;                                     ///< [m]
  double length = 0;                                     ///< [m], 0 when not given
};

struct ImageFrame {
  std::string id;                       ///< the image path without extension, relative to the dataset folder
  std::string group;                    ///< first path component (a TrashCan video), or "" at the top level
  std::string image_path;               ///< absolute
  std::vector<std::string> mask_paths;  ///< dataset format: one `.mask.png`; SUIM: the RO and WR masks (union)
  bool suim = false;                    ///< masks are 0/255 SUIM masks rather than 0/128/255
  std::vector<cv::Rect> targets;        ///< target boxes (exclusive cv::Rect of the inclusive pixel box)
  std::vector<std::string> instances;   ///< class of each target ("pipe", "box", "man-made")
  std::vector<std::optional<CylinderTruth>> cylinders;  ///< per target: its true cylinder when objects.csv has one (empty for SUIM)
};

/// The frames of a dataset folder: those objects.csv lists, or SUIM's images when there is no objects.csv
/// (targets = the connected components of RO | WR covering at least 0.2 % of the frame). Error(NotFound) for a
/// missing folder, Error(InvalidInput) for a malformed objects.csv or a folder with no frames.
std::vector<ImageFrame> readImageDataset(const std::string& dir);

/// The frame's ground-truth mask: 255 target, 128 another annotated object, 0 background (CV_8UC1), or an empty
/// Mat when the frame has no mask file. Error(InvalidInput) when a mask's size differs from `size`.
cv::Mat loadTargetMask(const ImageFrame& frame, cv::Size size);

/// One detection as the scorer sees it.
struct ScoredBox {
  cv::Rect box;
  double score = 0;
};

/// A frame's outcome: object-level matches at box IoU >= min_iou (greedy by score; each target matched once)
/// and the pixel counts of the union of the detection masks against mask == 255 (128 counted apart).
struct FrameScore {
  int tp = 0, fp = 0, fn = 0;
  bool negative = false;  ///< a frame without a target
  bool tn = false;        ///< a negative frame with no detection
  double best_iou = 0;    ///< the best box IoU of any detection with any target
  long long px_tp = 0, px_fp = 0, px_fn = 0, px_other = 0;  ///< px_other: detected pixels on 128 (not counted in fp)
};

double boxIoU(const cv::Rect& a, const cv::Rect& b);
/// Scores one frame. `detected` is the union of the detection masks (CV_8UC1, or empty = none); `truth` the
/// ground-truth mask (or empty: no pixel figures).
FrameScore scoreFrame(const std::vector<cv::Rect>& targets, const std::vector<ScoredBox>& detections, const cv::Mat& truth,
                      const cv::Mat& detected, double min_iou = 0.5);

/// Totals over frames, with the figures of Tables 1-2.
struct ScoreSummary {
  int frames = 0, target_frames = 0, tp = 0, fp = 0, fn = 0, tn = 0;
  int fp_on_targets = 0;  ///< false positives on frames that have a target
  long long px_tp = 0, px_fp = 0, px_fn = 0, px_other = 0;
  double iou_sum = 0;     ///< sum of best_iou over target frames
  void add(const FrameScore& s);
  double precision() const;                ///< tp / (tp + fp), all frames
  double recall() const;                   ///< tp / (tp + fn)
  double f() const;
  double precisionTargetsOnly() const;     ///< tp / (tp + fp on target frames): negatives left out
  double fTargetsOnly() const;
  double pixelPrecision() const;
  double pixelRecall() const;
  double meanIoU() const;                  ///< over target frames
};

}  // namespace objrec::underwater
