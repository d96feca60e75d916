#include "objrec/datagen/views.hpp"

#include "objrec/error.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>

namespace objrec::datagen {
namespace {
constexpr float kPi = 3.14159265358979f;
constexpr float kDeg = kPi / 180.f;
const RenderOptions kGeometryOnly{false, false};

Eigen::Vector3f direction(float azimuth, float elevation) {
  return {std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth), std::sin(elevation)};
}
}  // namespace

Eigen::Isometry3f lookAt(const Eigen::Vector3f& eye, const Eigen::Vector3f& target, const Eigen::Vector3f& up) {
  const Eigen::Vector3f z = (target - eye).normalized();
  Eigen::Vector3f u = up - up.dot(z) * z;
  if (u.norm() < 1e-4f) {  // looking along `up`: any perpendicular will do
    const Eigen::Vector3f alt = std::abs(z.x()) < 0.9f ? Eigen::Vector3f::UnitX() : Eigen::Vector3f::UnitY();
    u = alt - alt.dot(z) * z;
  }
  const Eigen::Vector3f y = -u.normalized();
  const Eigen::Vector3f x = y.cross(z);
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

std::vector<Eigen::Isometry3f> sampleViewSphere(int n, const ViewSphereParams& p, Rng& rng) {
  if (n < 1) throw Error(ErrorCode::InvalidInput, "need at least one view");
  if (!(p.radius_min_m > 0 && p.radius_max_m >= p.radius_min_m))
    throw Error(ErrorCode::InvalidInput, "view radius range must satisfy 0 < min <= max");
  if (!(p.elevation_min_deg >= -89 && p.elevation_max_deg <= 89 && p.elevation_max_deg > p.elevation_min_deg))
    throw Error(ErrorCode::InvalidInput, "view elevation range must satisfy -89 <= min < max <= 89 deg");
  // Fibonacci lattice on the band: z = sin(elevation) uniform gives equal area, azimuth steps by the golden angle.
  const float z0 = std::sin(p.elevation_min_deg * kDeg), z1 = std::sin(p.elevation_max_deg * kDeg);
  const float golden = kPi * (3.f - std::sqrt(5.f));
  const float start = uniform(rng, 0.f, 2 * kPi);
  std::vector<Eigen::Isometry3f> poses;
  for (int i = 0; i < n; ++i) {
    const float dz = (z1 - z0) / n;
    const float z = std::clamp(z0 + (i + 0.5f + p.jitter * uniform(rng, -0.5f, 0.5f)) * dz, z0, z1);
    const float az = start + i * golden + p.jitter * uniform(rng, -0.5f, 0.5f) * golden;
    const float r = uniform(rng, p.radius_min_m, p.radius_max_m);
    poses.push_back(lookAt(r * direction(az, std::asin(z)), Eigen::Vector3f::Zero()));
  }
  return poses;
}

Points3f voxelFilter(const Points3f& points, float voxel_m) {
  if (!(voxel_m > 0)) throw Error(ErrorCode::InvalidInput, "voxel size must be positive");
  using Key = std::array<std::int64_t, 3>;
  std::vector<std::pair<Key, std::uint32_t>> keyed;
  keyed.reserve(points.size());
  for (std::uint32_t i = 0; i < points.size(); ++i) {
    const auto& q = points[i];
    if (!q.allFinite()) continue;
    keyed.push_back({{std::int64_t(std::floor(q.x() / voxel_m)), std::int64_t(std::floor(q.y() / voxel_m)),
                      std::int64_t(std::floor(q.z() / voxel_m))}, i});
  }
  std::sort(keyed.begin(), keyed.end());
  Points3f out;
  for (std::size_t i = 0; i < keyed.size();) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    std::size_t j = i;
    for (; j < keyed.size() && keyed[j].first == keyed[i].first; ++j) sum += points[keyed[j].second].cast<double>();
    out.push_back((sum / double(j - i)).cast<float>());
    i = j;
  }
  return out;
}

Points3f captureModelView(const Mesh& mesh, const Eigen::Isometry3f& T_object_camera, const ModelViewParams& p, Rng& rng) {
  if (p.frames < 1) throw Error(ErrorCode::InvalidInput, "frames per view must be >= 1");
  const std::vector<RenderItem> items{{&mesh, T_object_camera.inverse(), 0}};
  thread_local RenderResult frame;  // reused: no per-view allocation of the per-pixel buffers
  renderInto(p.camera, items, frame, kGeometryOnly);  // the geometry is the same in every frame
  Aabb crop = meshBounds(mesh);
  crop.min.array() -= p.crop_margin_m;
  crop.max.array() += p.crop_margin_m;
  Points3f acc;
  for (int f = 0; f < p.frames; ++f) {
    const NoisyCloud noisy = applyNoise(frame, p.camera, p.noise, rng);
    for (std::size_t i = 0; i < noisy.size(); ++i) {
      if (noisy.label[i] != 0) continue;
      const Eigen::Vector3f q = T_object_camera * noisy.points[i];
      if (p.crop_margin_m < 0 || ((q.array() >= crop.min.array()).all() && (q.array() <= crop.max.array()).all()))
        acc.push_back(q);
    }
  }
  return p.voxel_m > 0 ? voxelFilter(acc, p.voxel_m) : acc;
}

Eigen::Isometry3f sampleQueryPose(const QueryPoseParams& p, const CameraIntrinsics& cam, Rng& rng) {
  if (!(p.distance_min_m > cam.near_m && p.distance_max_m >= p.distance_min_m))
    throw Error(ErrorCode::InvalidInput, "query distance range must satisfy near < min <= max");
  if (!(p.elevation_max_deg >= p.elevation_min_deg && p.elevation_min_deg >= -90 && p.elevation_max_deg <= 90))
    throw Error(ErrorCode::InvalidInput, "query elevation range must lie in [-90, 90] deg");
  if (!(p.image_offset >= 0 && p.image_offset < 1)) throw Error(ErrorCode::InvalidInput, "query image offset must be in [0, 1)");
  const float az = uniform(rng, 0.f, 2 * kPi);
  const float el = std::asin(uniform(rng, std::sin(p.elevation_min_deg * kDeg), std::sin(p.elevation_max_deg * kDeg)));
  const float dist = uniform(rng, p.distance_min_m, p.distance_max_m);
  const float roll = uniform(rng, -p.roll_max_deg, p.roll_max_deg) * kDeg;
  Eigen::Isometry3f T_object_camera = lookAt(dist * direction(az, el), Eigen::Vector3f::Zero());
  T_object_camera.linear() = T_object_camera.linear() * Eigen::AngleAxisf(roll, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  Eigen::Isometry3f T_camera_object = T_object_camera.inverse();
  // Move the object off the optical axis, keeping its depth.
  const float u = cam.cx + p.image_offset * uniform(rng, -1.f, 1.f) * cam.width / 2.f;
  const float v = cam.cy + p.image_offset * uniform(rng, -1.f, 1.f) * cam.height / 2.f;
  T_camera_object.translation() = cam.ray(u, v) * dist;
  return T_camera_object;
}

Mesh makeTablePlane(float sx, float sy) {
  const int nx = std::max(1, int(std::lround(sx / 0.05f))), ny = std::max(1, int(std::lround(sy / 0.05f)));
  Mesh m;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) m.vertices.emplace_back(sx * (float(i) / nx - 0.5f), sy * (float(j) / ny - 0.5f), 0.f);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 2, d = a + nx + 1;
      m.triangles.emplace_back(a, b, c);
      m.triangles.emplace_back(a, c, d);
    }
  return m;
}

SceneLayout sampleSceneLayout(const std::vector<Aabb>& object_bounds, const SceneParams& p, Rng& rng) {
  SceneLayout layout;
  // Camera: looking at the table centre from a random azimuth and elevation.
  const float az = uniform(rng, 0.f, 2 * kPi);
  const float el = uniform(rng, p.camera_elevation_min_deg, p.camera_elevation_max_deg) * kDeg;
  const float dist = uniform(rng, p.camera_distance_min_m, p.camera_distance_max_m);
  const Eigen::Vector3f target(0, 0, 0.06f);
  const Eigen::Isometry3f T_table_camera = lookAt(target + dist * direction(az, el), target);
  layout.T_camera_table = T_table_camera.inverse();
  // Objects: rejection sampling of footprint circles in the placement rectangle.
  std::vector<Eigen::Vector3f> placed;  // (x, y, radius)
  for (std::size_t k = 0; k < object_bounds.size(); ++k) {
    const Aabb& box = object_bounds[k];
    const Eigen::Vector3f size = box.size();
    const float radius = 0.5f * std::hypot(size.x(), size.y());
    bool ok = false;
    Eigen::Vector2f xy;
    for (int attempt = 0; attempt < 200 && !ok; ++attempt) {
      xy = {uniform(rng, -p.area_x_m / 2, p.area_x_m / 2), uniform(rng, -p.area_y_m / 2, p.area_y_m / 2)};
      ok = std::all_of(placed.begin(), placed.end(), [&](const Eigen::Vector3f& q) {
        return (xy - q.head<2>()).norm() >= radius + q.z() + p.gap_m;
      });
    }
    if (!ok) continue;
    placed.emplace_back(xy.x(), xy.y(), radius);
    Eigen::Isometry3f T_table_object = Eigen::Isometry3f::Identity();
    T_table_object.linear() = Eigen::AngleAxisf(uniform(rng, 0.f, 2 * kPi), Eigen::Vector3f::UnitZ()).toRotationMatrix();
    // Rest the bounding box's bottom on z = 0 (the object's origin is its box centre, so usually z = height / 2).
    T_table_object.translation() = Eigen::Vector3f(xy.x(), xy.y(), -box.min.z()) - T_table_object.linear() *
                                   Eigen::Vector3f(box.center().x(), box.center().y(), 0.f);
    layout.T_camera_object.push_back(layout.T_camera_table * T_table_object);
    layout.placed.push_back(static_cast<int>(k));
  }
  return layout;
}

}  // namespace objrec::datagen
