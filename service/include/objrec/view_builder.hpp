// Building one model view from frames (enrolment, paper 003 section IV): the frames of one viewpoint are
// accumulated to fill stereo gaps, voxel-grid filtered for uniform sampling, cleaned of outliers, given normals
// oriented towards the sensor, and described (FPFH at every configured radius, global descriptor).
#pragma once

#include "objrec/cloud.hpp"
#include "objrec/model.hpp"
#include "objrec/params.hpp"

#include <string>
#include <vector>

namespace objrec {

/// `frames` are in the object's frame (metres); `viewpoint` is the sensor origin in that frame, NaN if unknown
/// (normals then point away from the view's centroid). Throws Error(InvalidInput) when no frame has points or
/// fewer than `enrolment.min_points` remain after filtering.
ModelViewData buildView(const std::vector<PointCloud>& frames, const Eigen::Vector3f& viewpoint,
                        const EnrolmentParams& enrolment, const FeatureParams& features);

/// The sensor origin recorded in a frame (PCD VIEWPOINT), when it is plausible for a model view: outside the
/// view's own bounding box. Otherwise NaN (unknown).
Eigen::Vector3f viewpointOf(const PointCloud& frame);

}  // namespace objrec
