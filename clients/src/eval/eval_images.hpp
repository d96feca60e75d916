// objrec-eval --images: an image dataset folder (docs/dataset-format.md, "Image datasets") through the
// underwater detectors of objrec_underwater, scored by its evaluateImageDataset (the scoring objrec-underwater
// eval prints), with seed 000's Tables 1-4, the PR and ROC curves over sigma_th (Figures 8-9) and the latency
// percentiles per stage.
#pragma once

#include <string>
#include <vector>

namespace objrec::eval {

struct ImageEvalCommand {
  std::string images;       ///< dataset folder
  std::string predictions;  ///< image,instance,x0,y0,x1,y1,score
  std::string report;       ///< report JSON
  std::string plots;        ///< folder for precision_recall_sigma.png and roc_sigma.png ("" = none)
  std::string detector = "shape";
  std::string config;                ///< YAML with an `underwater:` section ("" = defaults)
  std::vector<std::string> sets;     ///< KEY=VALUE overrides of the section
  std::string sigma_sweep;           ///< comma-separated sigma_th values, "none", or "" = the default sweep
  std::string stereo_methods;        ///< Table 4's fits: comma-separated ransac, pso, de, pcl; "none"; "" = all four
};

/// Runs the command, prints the tables on stdout and writes the files. Returns the exit code (0).
int runImageEvaluation(const ImageEvalCommand& c);

}  // namespace objrec::eval
