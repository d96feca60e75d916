// Scoring an image dataset folder with the underwater detectors (image_eval.hpp).
#include "objrec/underwater/image_eval.hpp"

#include "objrec/error.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>

namespace objrec::underwater {

namespace {

std::string sizeText(cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

std::vector<ScoredBox> boxesOf(const std::vector<Detection>& dets) {
  std::vector<ScoredBox> out;
  for (const auto& d : dets) out.push_back({d.box, d.score});
  return out;
}

cv::Mat unionMask(const std::vector<Detection>& dets, cv::Size size) {
  cv::Mat m = cv::Mat::zeros(size, CV_8UC1);
  for (const auto& d : dets) m |= d.mask;
  return m;
}

}  // namespace

double meanOf(const std::vector<double>& v) { return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / double(v.size()); }

double stdOf(const std::vector<double>& v) {
  if (v.empty()) return 0.0;
  const double m = meanOf(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / double(v.size()));
}

double quantileOf(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(q * double(v.size() - 1) + 0.5))];
}

ImageEvalResult evaluateImageDataset(const std::vector<ImageFrame>& frames, const UnderwaterParams& params, const ImageEvalOptions& o) {
  ImageEvalResult r;
  const bool sweep = o.detector == DetectorKind::Shape && !o.sigma_sweep.empty();
  if (sweep) {
    r.sigma = o.sigma_sweep;
    r.sweep.resize(r.sigma.size());
  }
  for (const auto& f : frames) {
    const cv::Mat img = readColourImage(f.image_path);
    const cv::Mat truth = loadTargetMask(f, img.size());
    const cv::Mat excl =
        params.exclusion_mask.empty() ? cv::Mat() : readMaskImage(params.exclusion_mask, img.size(), "exclusion mask");
    if (o.camera && o.camera->size != img.size())
      throw Error(ErrorCode::InvalidInput, o.camera->path + " is for " + sizeText(o.camera->size) + " images, frame '" + f.id + "' is " +
                                               sizeText(img.size()));
    const FrameOutput out = detectFrame(img, params, o.detector, excl);
    FrameEval fe;
    fe.id = f.id;
    fe.group = f.group;
    fe.targets = int(f.targets.size());
    fe.detections = boxesOf(out.detections);
    fe.score = scoreFrame(f.targets, fe.detections, truth, out.mask, o.min_iou);
    fe.ms_enhance = out.ms_enhance;
    fe.ms_detect = out.ms_detect;
    r.total.add(fe.score);
    r.groups[f.group].add(fe.score);
    if (sweep) {
      // The sweep runs on the enhanced image apart from the timed run, so that its cost is not the frame's.
      const cv::Mat enhanced = enhance(img, params.enhance);
      const auto per_sigma = roiShapeSweep(enhanced, params.shape, r.sigma, excl);
      for (std::size_t i = 0; i < per_sigma.size(); ++i) {
        fe.sweep.push_back(scoreFrame(f.targets, boxesOf(per_sigma[i]), truth, unionMask(per_sigma[i], img.size()), o.min_iou));
        r.sweep[i].add(fe.sweep.back());
      }
    }
    if (o.camera)
      for (std::size_t t = 0; t < f.targets.size(); ++t) {
        if (t >= f.cylinders.size() || !f.cylinders[t]) continue;
        const CylinderTruth& truth_cyl = *f.cylinders[t];
        MonoDistance m;
        m.image = f.id;
        m.target = int(t);
        m.true_distance = truth_cyl.distance();
        const Detection* best = nullptr;
        double best_iou = o.min_iou;
        for (const auto& d : out.detections) {
          const double iou = boxIoU(d.box, f.targets[t]);
          if (iou >= best_iou) best = &d, best_iou = iou;
        }
        if (!best) {
          m.reason = "not detected";
        } else {
          m.detected = true;
          MonoCylinderParams cyl = params.cylinder;
          cyl.radius = truth_cyl.radius;
          const CylinderPose pose = cylinderPoseOf(*best, img, o.camera->K, cyl);
          m.valid = pose.valid;
          m.distance = pose.distance;
          m.reason = pose.reason;
        }
        r.distances.push_back(m);
      }
    if (o.on_frame) o.on_frame(f, img, truth, out);
    r.frames.push_back(std::move(fe));
  }
  return r;
}

void writeImagePredictions(const std::string& path, const ImageEvalResult& result) {
  std::ofstream csv(path);
  if (!csv) throw Error(ErrorCode::Io, "cannot write '" + path + "'");
  csv << "image,instance,x0,y0,x1,y1,score\n";
  for (const auto& f : result.frames) {
    if (f.detections.empty()) csv << f.id << ",none,,,,,\n";
    for (std::size_t i = 0; i < f.detections.size(); ++i) {
      const auto& b = f.detections[i].box;
      csv << f.id << "," << i << "," << b.x << "," << b.y << "," << b.x + b.width - 1 << "," << b.y + b.height - 1 << ","
          << f.detections[i].score << "\n";
    }
  }
  csv.flush();
  if (!csv) throw Error(ErrorCode::Io, "writing '" + path + "' failed");
}

}  // namespace objrec::underwater
