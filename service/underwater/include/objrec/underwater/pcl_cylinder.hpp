// PCL's cylinder segmentation as the reference of the stereo cylinder fits (issue 11: SACMODEL_CYLINDER is the
// reference for RANSAC), and the table removal of PCL's cylinder tutorial. Eigen in this header; PCL only in
// pcl_cylinder.cpp (library objrec_underwater_pcl, linked by the tool and the tests, not by objrec_underwater).
#pragma once

#include "objrec/underwater/cylinder_fit.hpp"

namespace objrec::underwater {

/// pcl::SACSegmentationFromNormals with SACMODEL_CYLINDER and SAC_RANSAC on the same terms as fitCylinder's RANSAC:
/// normal distance weight 1 - w, threshold, radius limits (or known +- tolerance), ransac.max_iterations and
/// confidence, coefficients optimised (PCL's least squares on the inliers). `normals` must match `points` (finite
/// pairs only are used). The result is reported as fitCylinder's (axis point nearest the inliers' centroid,
/// inliers by eq. 8, rms of eq. 6); `iterations` is 0 (PCL does not say), ms_fit times segment() alone.
CylinderFit fitCylinderPcl(const Cloud3f& points, const Cloud3f& normals, const CylinderFitConfig& config,
                           std::optional<double> known_radius = std::nullopt);

/// PCL's tutorial step before the cylinder: the dominant plane by SACMODEL_NORMAL_PLANE (RANSAC, `iterations`,
/// `threshold`, normal weight `normal_weight`), removed. Returns the indices of the points kept (finite ones
/// off the plane); `plane` gets its coefficients a, b, c, d.
std::vector<std::size_t> removeDominantPlane(const Cloud3f& points, const Cloud3f& normals, double threshold, double normal_weight,
                                             int iterations, Eigen::Vector4d* plane = nullptr);

}  // namespace objrec::underwater
