// Seed 000 section 3.1: image enhancement (colour restoration, contrast mask on CIELAB L, CLAHE).
#include "objrec/underwater/underwater.hpp"

#include "check.hpp"

#include <opencv2/imgproc.hpp>

namespace objrec::underwater {

const char* toString(ColourMethod m) {
  switch (m) {
    case ColourMethod::None: return "none";
    case ColourMethod::GrayWorld: return "gray_world";
    case ColourMethod::RedCompensation: return "red_compensation";
  }
  return "none";
}

namespace {

// Applies `f` to the L channel of the image in 8-bit CIELAB and converts back.
template <class F>
cv::Mat onLightness(const cv::Mat& bgr, F f) {
  cv::Mat lab;
  cv::cvtColor(bgr, lab, cv::COLOR_BGR2Lab);
  std::vector<cv::Mat> ch;
  cv::split(lab, ch);
  ch[0] = f(ch[0]);
  cv::merge(ch, lab);
  cv::Mat out;
  cv::cvtColor(lab, out, cv::COLOR_Lab2BGR);
  return out;
}

}  // namespace

cv::Mat restoreColour(const cv::Mat& bgr, const ColourRestoreParams& p) {
  requireBgr(bgr, "restoreColour");
  if (p.method == ColourMethod::None) return bgr.clone();
  cv::Mat f;
  bgr.convertTo(f, CV_32FC3, 1.0 / 255.0);
  const cv::Scalar mean = cv::mean(f);
  std::vector<cv::Mat> ch;
  cv::split(f, ch);  // B, G, R
  if (p.method == ColourMethod::GrayWorld) {
    const double grey = (mean[0] + mean[1] + mean[2]) / 3.0;
    for (int c = 0; c < 3; ++c) ch[c] *= grey / std::max(mean[c], 1e-3);
  } else {
    // Water absorbs red first; green survives and carries the missing red's structure (Ancuti et al. 2018).
    cv::Mat gain = (1.0 - ch[2]).mul(ch[1]);
    ch[2] += gain * (p.red_alpha * (mean[1] - mean[2]));
  }
  cv::merge(ch, f);
  cv::Mat out;
  f.convertTo(out, CV_8UC3, 255.0);  // saturates
  return out;
}

cv::Mat contrastMaskL(const cv::Mat& l, const ContrastMaskParams& p) {
  if (l.empty() || l.type() != CV_8UC1) throw Error(ErrorCode::InvalidInput, "contrastMaskL: needs an 8-bit single-channel image");
  cv::Mat blur;
  cv::medianBlur(l, blur, p.median_size);
  cv::Mat out;
  // L_out = gain L_in - (gain - 1) L_blur; addWeighted saturates to 0..255.
  cv::addWeighted(l, p.gain, blur, -(p.gain - 1.0), 0.0, out);
  return out;
}

cv::Mat contrastMask(const cv::Mat& bgr, const ContrastMaskParams& p) {
  requireBgr(bgr, "contrastMask");
  if (!p.enabled) return bgr.clone();
  return onLightness(bgr, [&](const cv::Mat& l) { return contrastMaskL(l, p); });
}

cv::Mat clahe(const cv::Mat& bgr, const ClaheParams& p) {
  requireBgr(bgr, "clahe");
  if (!p.enabled) return bgr.clone();
  cv::Ptr<cv::CLAHE> c = cv::createCLAHE(p.clip_limit, cv::Size(p.tiles, p.tiles));
  return onLightness(bgr, [&](const cv::Mat& l) {
    cv::Mat out;
    c->apply(l, out);
    return out;
  });
}

cv::Mat enhance(const cv::Mat& bgr, const EnhanceParams& p) {
  requireBgr(bgr, "enhance");
  const cv::Mat img = restoreColour(bgr, p.colour);  // 1. colour restoration (not in the seed)
  if (!p.contrast_mask.enabled && !p.clahe.enabled) return img;
  // Steps 2 and 3 share one trip to CIELAB and back (what contrastMask then clahe would do, at half the cost).
  cv::Ptr<cv::CLAHE> c = cv::createCLAHE(p.clahe.clip_limit, cv::Size(p.clahe.tiles, p.clahe.tiles));
  return onLightness(img, [&](const cv::Mat& l) {
    cv::Mat out = p.contrast_mask.enabled ? contrastMaskL(l, p.contrast_mask) : l;  // 2. seed 3.1: contrast mask on L
    if (p.clahe.enabled) c->apply(out, out);                                         // 3. seed 3.1: CLAHE on L
    return out;
  });
}

}  // namespace objrec::underwater
