#include "objrec/scansim/raycaster.hpp"

#include "objrec/error.hpp"

#include <embree3/rtcore.h>

#include <cmath>
#include <string>

namespace objrec::scansim {
namespace {

RTCDevice dev() { return static_cast<RTCDevice>(Device::instance().handle()); }

void checkDevice(const char* what) {
  const RTCError e = rtcGetDeviceError(dev());
  if (e != RTC_ERROR_NONE) throw Error(ErrorCode::Internal, std::string("Embree: ") + what + " failed (error " + std::to_string(int(e)) + ")");
}

void initRay(RTCRay& ray, const Eigen::Vector3f& o, const Eigen::Vector3f& d, float t_min, float t_max) {
  ray.org_x = o.x();
  ray.org_y = o.y();
  ray.org_z = o.z();
  ray.dir_x = d.x();
  ray.dir_y = d.y();
  ray.dir_z = d.z();
  ray.tnear = t_min;
  ray.tfar = t_max;
  ray.time = 0.f;
  ray.mask = 0xFFFFFFFFu;
  ray.id = 0;
  ray.flags = 0;
}

}  // namespace

float Camera::fovX() const { return 2.f * std::atan(0.5f * float(width) / fx); }
float Camera::fovY() const { return 2.f * std::atan(0.5f * float(height) / fy); }

Device& Device::instance() {
  static Device d;
  return d;
}

Device::Device() {
  device_ = rtcNewDevice(nullptr);
  if (!device_) throw Error(ErrorCode::Internal, "Embree: cannot create a device (rtcNewDevice)");
}

Device::~Device() { rtcReleaseDevice(static_cast<RTCDevice>(device_)); }

Shape::Shape(Mesh mesh) : mesh_(std::move(mesh)) {
  if (mesh_.empty()) throw Error(ErrorCode::InvalidInput, "cannot cast rays at an empty mesh");
  RTCScene scene = rtcNewScene(dev());
  rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry g = rtcNewGeometry(dev(), RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                        mesh_.vertices.size()));
  auto* t = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                                           mesh_.triangles.size()));
  if (!v || !t) {
    rtcReleaseGeometry(g);
    rtcReleaseScene(scene);
    checkDevice("allocating mesh buffers");
    throw Error(ErrorCode::Internal, "Embree: cannot allocate mesh buffers");
  }
  for (std::size_t i = 0; i < mesh_.vertices.size(); ++i)
    for (int k = 0; k < 3; ++k) v[3 * i + k] = mesh_.vertices[i][k];
  for (std::size_t i = 0; i < mesh_.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) t[3 * i + k] = static_cast<unsigned>(mesh_.triangles[i][k]);
  rtcCommitGeometry(g);
  rtcAttachGeometryByID(scene, g, 0);
  rtcReleaseGeometry(g);
  rtcCommitScene(scene);
  checkDevice("building a mesh's hierarchy");
  scene_ = scene;
}

Shape::~Shape() { rtcReleaseScene(static_cast<RTCScene>(scene_)); }

Scene::Scene(std::vector<Placement> placements) : placements_(std::move(placements)) {
  RTCScene scene = rtcNewScene(dev());
  rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
  for (std::size_t i = 0; i < placements_.size(); ++i) {
    const Placement& p = placements_[i];
    if (!p.shape || p.label < 0) throw Error(ErrorCode::Internal, "a placement needs a shape and a label >= 0");
    RTCGeometry g = rtcNewGeometry(dev(), RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(g, static_cast<RTCScene>(p.shape->handle()));
    const Eigen::Matrix<float, 3, 4> m = p.T_camera_shape.matrix().topRows<3>();  // column-major 3x4
    rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, m.data());
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(scene, g, static_cast<unsigned>(i));
    rtcReleaseGeometry(g);
  }
  rtcCommitScene(scene);
  checkDevice("building a scene");
  scene_ = scene;
}

Scene::~Scene() { rtcReleaseScene(static_cast<RTCScene>(scene_)); }

Hit Scene::cast(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float t_min, float t_max) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  initRay(rh.ray, origin, dir, t_min, t_max);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(static_cast<RTCScene>(scene_), &ctx, &rh);
  Hit hit;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID || rh.hit.instID[0] == RTC_INVALID_GEOMETRY_ID) return hit;
  const Placement& p = placements_[rh.hit.instID[0]];
  hit.range = rh.ray.tfar;
  hit.label = p.label;
  // The geometric normal from the triangle itself, moved to the camera frame (the inverse transpose handles a
  // scaled placement), turned towards the ray origin.
  const Mesh& mesh = p.shape->mesh();
  const Eigen::Vector3i& tri = mesh.triangles[rh.hit.primID];
  const Eigen::Vector3f a = mesh.vertices[tri[0]], b = mesh.vertices[tri[1]], c = mesh.vertices[tri[2]];
  Eigen::Vector3f n = p.T_camera_shape.linear().inverse().transpose() * (b - a).cross(c - a);
  n.normalize();
  if (n.dot(dir) > 0) n = -n;
  hit.normal = n;
  return hit;
}

bool Scene::blocked(const Eigen::Vector3f& from, const Eigen::Vector3f& to, float margin) const {
  const Eigen::Vector3f d = to - from;
  const float len = d.norm();
  if (len <= margin) return false;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay ray;
  initRay(ray, from, d / len, 0.f, len - margin);
  rtcOccluded1(static_cast<RTCScene>(scene_), &ctx, &ray);
  return ray.tfar < 0;  // Embree sets tfar to -inf when something is in the way
}

std::size_t RangeImage::count(int l) const {
  std::size_t n = 0;
  for (auto x : label) n += x == l;
  return n;
}

namespace {
RangeImage emptyImage(const Camera& camera) {
  RangeImage img;
  img.width = camera.width;
  img.height = camera.height;
  img.range.assign(camera.pixels(), std::numeric_limits<float>::infinity());
  img.normal.assign(camera.pixels(), Eigen::Vector3f::Zero());
  img.label.assign(camera.pixels(), -1);
  return img;
}

void castInto(RangeImage& img, const Scene& scene, const Camera& camera, std::size_t i) {
  const int u = int(i % std::size_t(camera.width)), v = int(i / std::size_t(camera.width));
  const Hit h = scene.cast(Eigen::Vector3f::Zero(), camera.rayDirection(u, v));
  if (!h.valid()) return;
  img.range[i] = h.range;
  img.normal[i] = h.normal;
  img.label[i] = static_cast<std::int8_t>(h.label);
}
}  // namespace

RangeImage castImage(const Scene& scene, const Camera& camera) {
  RangeImage img = emptyImage(camera);
  for (std::size_t i = 0; i < camera.pixels(); ++i) castInto(img, scene, camera, i);
  return img;
}

RangeImage castPixels(const Scene& scene, const Camera& camera, const std::vector<std::uint32_t>& pixels) {
  RangeImage img = emptyImage(camera);
  for (const std::uint32_t i : pixels)
    if (i < camera.pixels()) castInto(img, scene, camera, i);
  return img;
}

}  // namespace objrec::scansim
