#include "objrec/model.hpp"

#include "model_index.hpp"
#include "objrec/error.hpp"
#include "objrec/features.hpp"
#include "pipeline.hpp"

#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>

namespace objrec {

namespace {

const FpfhSet* findRadius(const ModelViewData& view, float radius) {
  for (const auto& set : view.fpfh)
    if (std::abs(set.radius - radius) < 1e-6f) return &set;
  return nullptr;
}

// Recomputes the descriptors of a view stored under other feature parameters (or without some radius).
// Returns whether anything was computed.
bool completeDescriptors(ModelViewData& view, const FeatureParams& params) {
  bool complete = view.global_descriptor.size() == std::size_t(globalDescriptorSize(params.fpfh_radii.size())) &&
                  view.descriptor_signature == descriptorSignature(params);
  for (float r : params.fpfh_radii) complete = complete && findRadius(view, r) != nullptr;
  if (complete) return false;
  computeViewDescriptors(view, params);
  return true;
}

std::shared_ptr<const ModelView> makeView(ModelViewData data, const FeatureParams& params) {
  auto view = std::make_shared<ModelView>();
  view->data = std::move(data);
  view->centroid = centroid(view->data.cloud.points);
  auto index = std::make_shared<ViewIndex>();
  index->points = std::make_unique<PointIndex>(view->data.cloud.points);
  for (float r : params.fpfh_radii) {
    const FpfhSet* set = findRadius(view->data, r);
    index->fpfh_sets.push_back(set);
    index->fpfh.push_back(std::make_unique<FeatureIndex>(set->values, kFpfhSize));
  }
  view->index = std::move(index);
  return view;
}

float diameterOf(const Points3f& points) {
  const std::size_t stride = std::max<std::size_t>(1, points.size() / 1500);
  float best = 0;
  for (std::size_t a = 0; a < points.size(); a += stride)
    for (std::size_t b = a + stride; b < points.size(); b += stride)
      best = std::max(best, (points[a] - points[b]).squaredNorm());
  return std::sqrt(best);
}

// The view's points in a z-buffer around its sensor, looking at the view's middle (nothing when the viewpoint is
// unknown). Cells as the scene's (ScoringParams::visibility_cell_voxels) at the view's distance.
std::optional<ViewSight> viewSight(const ModelViewData& view, const ScoringParams& scoring, float voxel_size) {
  if (!view.viewpoint.allFinite() || view.cloud.empty()) return std::nullopt;
  Eigen::Vector3f middle = Eigen::Vector3f::Zero();
  for (const auto& p : view.cloud.points) middle += p;
  middle /= float(view.cloud.size());
  const Eigen::Vector3f z = middle - view.viewpoint;
  const float range = z.norm();
  if (!(range > 1e-3f)) return std::nullopt;
  Eigen::Matrix3f R_object_sensor;
  R_object_sensor.col(2) = z / range;
  R_object_sensor.col(0) = R_object_sensor.col(2).unitOrthogonal();
  R_object_sensor.col(1) = R_object_sensor.col(2).cross(R_object_sensor.col(0));
  Eigen::Isometry3f T_sensor_object = Eigen::Isometry3f::Identity();
  T_sensor_object.linear() = R_object_sensor.transpose();
  T_sensor_object.translation() = -(R_object_sensor.transpose() * view.viewpoint);
  auto depth = std::make_shared<pipeline::DepthBuffer>(T_sensor_object, scoring.visibility_cell_voxels * voxel_size / range);
  std::vector<pipeline::DepthBuffer::Cell> cells;
  std::vector<float> ranges;
  for (const auto& p : view.cloud.points) {
    pipeline::DepthBuffer::Cell c;
    float r;
    if (!depth->locate(p, c, r)) continue;
    cells.push_back(c);
    ranges.push_back(r);
  }
  depth->assign(cells, ranges);
  return ViewSight{view.viewpoint, std::move(depth)};
}

std::shared_ptr<const ObjectModel> makeObject(const std::string& name, std::vector<std::shared_ptr<const ModelView>> views,
                                              const RecognitionParams& recognition, float proximity_distance) {
  const FeatureParams& params = recognition.features;
  auto object = std::make_shared<ObjectModel>();
  object->name = name;
  object->views = std::move(views);
  Points3f points, normals;
  for (const auto& v : object->views) {
    points.insert(points.end(), v->data.cloud.points.begin(), v->data.cloud.points.end());
    normals.insert(normals.end(), v->data.cloud.normals.begin(), v->data.cloud.normals.end());
  }
  OrientedPoints fused = voxelFilter(points, normals, params.voxel_size);
  object->fused = dropInvalidNormals(fused.points, fused.normals);
  object->extent = principalExtents(object->fused.points);
  object->diameter = diameterOf(object->fused.points);
  object->noise = surfaceNoise(object->fused.points, recognition.scoring.noise_radius);
  auto index = std::make_shared<ObjectIndex>();
  index->fused = std::make_unique<PointIndex>(object->fused.points);
  index->near = ProximityGrid(object->fused.points, object->fused.normals, proximity_distance);
  const std::size_t stride = std::max<std::size_t>(1, object->fused.size() / 400);
  for (std::size_t i = 0; i < object->fused.size(); i += stride) index->samples.push_back(std::uint32_t(i));
  for (const auto& v : object->views)
    if (auto sight = viewSight(v->data, recognition.scoring, params.voxel_size)) index->sights.push_back(std::move(*sight));
  object->index = std::move(index);
  object->near_symmetries =
      pipeline::nearSymmetries(*object, recognition.icp, recognition.alternatives, recognition.scoring.inlier_distance);
  object->near_revolution =
      pipeline::nearRevolutionAxis(*object, recognition.alternatives, recognition.scoring.inlier_distance);
  return object;
}

// Identity of an object's view set, to reuse unchanged objects from the previous library.
std::set<std::int64_t> viewIds(const ObjectModel& object) {
  std::set<std::int64_t> ids;
  for (const auto& v : object.views) ids.insert(v->data.id);
  return ids;
}

// Everything nearSymmetries and nearRevolutionAxis read: an object is reused from the previous library only when these are unchanged.
std::vector<double> symmetryInputs(const RecognitionParams& r) {
  const IcpParams& i = r.icp;
  const AlternativeParams& a = r.alternatives;
  return {double(i.max_iterations), i.max_correspondence_distance, i.convergence_translation, i.convergence_rotation_deg,
          double(i.max_points), double(i.screening_points), double(i.screening_iterations), double(a.enabled),
          a.min_overlap, a.max_overlap, double(a.max_per_object), a.turn_step_deg, double(a.normal_axes), a.revolution_min_overlap, r.scoring.inlier_distance,
          r.scoring.visibility_cell_voxels};  // and the views' sights
}

}  // namespace

std::shared_ptr<const ModelLibrary> ModelLibrary::build(std::vector<ModelViewData> views,
                                                        const RecognitionParams& recognition,
                                                        std::uint64_t catalogue_version,
                                                        const std::shared_ptr<const ModelLibrary>& previous,
                                                        std::vector<NamedPrimitive> primitives) {
  const FeatureParams& params = recognition.features;
  const float proximity = recognition.ransac.inlier_distance;
  std::shared_ptr<ModelLibrary> lib(new ModelLibrary());
  lib->params_ = params;
  lib->proximity_distance_ = proximity;
  lib->symmetry_inputs_ = symmetryInputs(recognition);
  lib->catalogue_version_ = catalogue_version;
  std::sort(views.begin(), views.end(), [](const ModelViewData& a, const ModelViewData& b) {
    return std::tie(a.object, a.name, a.id) < std::tie(b.object, b.name, b.id);
  });

  // Group by object.
  std::vector<std::string> names;
  std::vector<std::vector<std::size_t>> members;
  for (std::size_t i = 0; i < views.size(); ++i) {
    if (views[i].cloud.empty()) throw Error(ErrorCode::Database, "view '" + views[i].object + "/" + views[i].name + "' has no points");
    if (names.empty() || names.back() != views[i].object) { names.push_back(views[i].object); members.emplace_back(); }
    members.back().push_back(i);
  }

  std::vector<std::shared_ptr<const ObjectModel>> objects(names.size());
  std::vector<int> recomputed(views.size(), 0);
  tbb::parallel_for(std::size_t(0), names.size(), [&](std::size_t o) {
    std::set<std::int64_t> ids;
    for (std::size_t i : members[o]) ids.insert(views[i].id);
    if (previous) {
      const ObjectModel* old = previous->findObject(names[o]);
      // Ids are assigned by the database and never reused, so an equal id set means unchanged views.
      if (old && !ids.count(0) && viewIds(*old) == ids &&
          descriptorSignature(previous->params_) == descriptorSignature(params) && previous->proximity_distance_ == proximity &&
          previous->symmetry_inputs_ == lib->symmetry_inputs_) {
        objects[o] = previous->objects_[previous->object_by_name_.at(names[o])];
        return;
      }
    }
    std::vector<std::shared_ptr<const ModelView>> object_views;
    for (std::size_t i : members[o]) {
      recomputed[i] = completeDescriptors(views[i], params) ? 1 : 0;
      object_views.push_back(makeView(std::move(views[i]), params));
    }
    objects[o] = makeObject(names[o], std::move(object_views), recognition, proximity);
  });

  for (std::size_t o = 0; o < objects.size(); ++o) {
    lib->object_by_name_[names[o]] = o;
    for (const auto& v : objects[o]->views) {
      if (std::abs(v->data.voxel_size - params.voxel_size) > 0.01f * params.voxel_size)
        spdlog::warn("view {}/{} was filtered at {} m but recognition uses {} m voxels; re-enrol it for best results",
                     v->data.object, v->data.name, v->data.voxel_size, params.voxel_size);
      lib->views_.push_back(v);
    }
  }
  lib->objects_ = std::move(objects);
  lib->missing_descriptors_ = std::size_t(std::count(recomputed.begin(), recomputed.end(), 1));

  auto global = std::make_shared<GlobalIndex>();
  const int dim = globalDescriptorSize(params.fpfh_radii.size());
  std::vector<float> rows;
  rows.reserve(lib->views_.size() * std::size_t(dim));
  for (const auto& v : lib->views_) rows.insert(rows.end(), v->data.global_descriptor.begin(), v->data.global_descriptor.end());
  global->descriptors = std::make_unique<FeatureIndex>(std::move(rows), dim);
  // The shortlist's vote index, only when votes are asked for (it holds every view's keypoints).
  std::vector<float> keypoint_rows;
  const ShortlistParams& shortlist = recognition.shortlist;
  for (std::size_t o = 0; o < lib->objects_.size() && shortlist.enabled && shortlist.vote_objects > 0; ++o)
    for (const auto& v : lib->objects_[o]->views) {
      if (v->data.fpfh.empty()) continue;
      const FpfhSet& set = v->data.fpfh.front();
      const std::size_t cap = shortlist.vote_view_keypoints > 0 ? std::size_t(shortlist.vote_view_keypoints) : set.size();
      const std::size_t n = std::min(cap, set.size());
      for (std::size_t i = 0; i < n; ++i) {
        const float* row = set.row(set.size() * i / n);  // evenly spread over the view's keypoints
        keypoint_rows.insert(keypoint_rows.end(), row, row + kFpfhSize);
      }
      global->keypoint_object.insert(global->keypoint_object.end(), n, std::uint32_t(o));
    }
  FeatureSearch vote_search;
  vote_search.approximate = shortlist.vote_approximate;
  vote_search.checks = shortlist.vote_checks;
  global->keypoints = std::make_unique<FeatureIndex>(std::move(keypoint_rows), kFpfhSize, vote_search);
  lib->global_index_ = std::move(global);

  std::sort(primitives.begin(), primitives.end(),
            [](const NamedPrimitive& a, const NamedPrimitive& b) { return a.object < b.object; });
  for (const NamedPrimitive& p : primitives) {
    const Primitive& s = p.primitive;
    const bool sizes_ok = s.shape == PrimitiveShape::Cylinder ? s.radius > 0 && s.length >= 0
                                                              : (s.sides.array() > 0).all();
    if (!sizes_ok || !s.sides.allFinite() || !std::isfinite(s.radius) || !std::isfinite(s.length))
      throw Error(ErrorCode::Database, "primitive '" + p.object + "' has a size that is not > 0");
    if (lib->object_by_name_.count(p.object))
      throw Error(ErrorCode::Database, "primitive '" + p.object + "' is also an object with views");
  }
  lib->primitives_ = std::move(primitives);
  return lib;
}

const NamedPrimitive* ModelLibrary::findPrimitive(const std::string& name) const {
  for (const NamedPrimitive& p : primitives_)
    if (p.object == name) return &p;
  return nullptr;
}

const ObjectModel* ModelLibrary::findObject(const std::string& name) const {
  const auto it = object_by_name_.find(name);
  return it == object_by_name_.end() ? nullptr : objects_[it->second].get();
}

}  // namespace objrec
