#include "objrec/datagen/presets.hpp"

#include "objrec/datagen/mesh_io.hpp"
#include "objrec/datagen/shapes.hpp"
#include "objrec/error.hpp"

#include <cmath>

namespace objrec::datagen {
namespace {

/// Real meshes of the CGAL data set used by the benchmarks, enrolled and not enrolled.
const std::vector<std::string> kEnrolledMeshes{"bull", "bunny00", "armadillo", "elk", "mushroom", "femur",
                                               "knot1", "turbine", "pig", "head", "cheese", "bones"};
const std::vector<std::string> kUnknownMeshes{"diplodocus", "blobby"};
/// Catalogue shapes kept out of the benchmarks' databases, each resembling an enrolled one (mallet ~ hammer,
/// detergent_bottle ~ spray_bottle, l_bracket ~ boxes, cone ~ bottle). The cup is held out too, but it is not a
/// benchmark unknown: within the sensor's noise it is a copy of the can or the mug from many viewpoints, so it
/// has its own preset (near-confusers) and its own line in the README.
const std::vector<std::string> kUnknownShapes{"mallet", "detergent_bottle", "l_bracket", "cone", "cup"};

std::vector<std::string> existingMeshes(const std::string& dir, const std::vector<std::string>& names) {
  std::vector<std::string> out;
  if (dir.empty()) return out;
  for (const auto& n : names)
    if (!findMeshFile(dir, n).empty()) out.push_back(n);
  return out;
}

bool isUnknownShape(const std::string& n) {
  for (const auto& u : kUnknownShapes)
    if (u == n) return true;
  return false;
}

/// 4 unknown objects: two look-alikes of enrolled objects, then real meshes when available, then catalogue shapes.
std::vector<std::string> benchmarkUnknown(const std::string& meshes_dir) {
  std::vector<std::string> u{"mallet", "detergent_bottle"};
  for (const auto& m : existingMeshes(meshes_dir, kUnknownMeshes)) u.push_back(m);
  for (std::size_t k = 2; u.size() < 4; ++k) u.push_back(kUnknownShapes[k]);
  return u;
}

const std::vector<std::string> kBenchmarkObjects{"cereal_box", "book", "tea_box", "bottle", "can", "mug",
                                                 "bowl", "hammer", "wrench", "spray_bottle", "drill", "screwdriver"};

}  // namespace

std::vector<std::string> presetNames() {
  return {"demo", "test-small", "benchmark", "benchmark-1000", "scenes", "near-confusers", "wide"};
}

DatasetSpec presetSpec(const std::string& name, const std::string& meshes_dir) {
  DatasetSpec s;
  s.preset = name;
  s.meshes_dir = meshes_dir;
  if (name == "demo") {
    s.objects = {"cereal_box", "bottle", "mug", "hammer", "spray_bottle", "drill"};
    s.unknown = {"mallet"};
    s.views = 6;
    s.frames = 4;
    s.queries = 12;
    s.unknown_fraction = 0.17f;
    s.scenes = 2;
  } else if (name == "test-small") {
    s.objects = {"cereal_box", "mug", "hammer"};
    s.unknown = {"torus"};
    s.views = 4;
    s.frames = 2;
    s.queries = 8;
    s.unknown_fraction = 0.25f;
    s.scenes = 2;
    s.scene.objects_max = 3;
  } else if (name == "benchmark") {
    // The seed's protocol: isolated objects (as after ROI extraction). Scenes have their own preset.
    s.objects = kBenchmarkObjects;
    for (const auto& m : existingMeshes(meshes_dir, kEnrolledMeshes)) s.objects.push_back(m);
    s.unknown = benchmarkUnknown(meshes_dir);
    s.views = 8;
    s.frames = 4;
    s.queries = 400;
    s.unknown_fraction = 0.15f;
    s.scenes = 0;
  } else if (name == "wide") {
    // The benchmark's objects seen from almost the whole sphere (from below too) at 0.4-1.2 m: a second tuning set
    // whose views and distances the benchmark does not cover. Seed 5, so that its queries differ from the
    // benchmark's (--seed overrides it).
    s = presetSpec("benchmark", meshes_dir);
    s.preset = name;
    s.seed = 5;
    s.view_sphere.elevation_min_deg = -80.f;
    s.view_sphere.elevation_max_deg = 85.f;
    s.view_sphere.radius_min_m = 0.4f;
    s.view_sphere.radius_max_m = 1.2f;
    s.query_pose.elevation_min_deg = -80.f;
    s.query_pose.elevation_max_deg = 85.f;
    s.query_pose.distance_min_m = 0.4f;
    s.query_pose.distance_max_m = 1.2f;
  } else if (name == "scenes") {
    // Table-top scenes of the benchmark's objects (2-4 per scene, occluding each other, 15 % unknown).
    s.objects = kBenchmarkObjects;
    s.unknown = benchmarkUnknown(meshes_dir);
    s.views = 8;
    s.frames = 4;
    s.queries = 0;
    s.unknown_fraction = 0.15f;
    s.scenes = 40;
  } else if (name == "near-confusers") {
    // Only the cup, which is not enrolled: how often is it taken for the can or the mug it resembles?
    s.objects = kBenchmarkObjects;
    s.unknown = {"cup"};
    s.views = 8;
    s.frames = 4;
    s.queries = 60;
    s.unknown_fraction = 1.0f;
    s.scenes = 0;
  } else if (name == "benchmark-1000") {
    // ~125 objects x 8 views: every catalogue shape that is not held out, in k dimension variants, plus the meshes.
    const auto meshes = existingMeshes(meshes_dir, kEnrolledMeshes);
    std::vector<std::string> shapes;
    for (const auto& info : shapeCatalogue())
      if (!isUnknownShape(info.name)) shapes.push_back(info.name);
    const int target = 125;
    const int per_shape = static_cast<int>(std::ceil(double(target - int(meshes.size())) / double(shapes.size())));
    for (int k = 0; k < per_shape; ++k)
      for (const auto& sh : shapes) s.objects.push_back(k == 0 ? sh : sh + "_v" + std::to_string(k));
    for (const auto& m : meshes) s.objects.push_back(m);
    s.unknown = benchmarkUnknown(meshes_dir);
    s.views = 8;
    s.frames = 4;
    s.queries = 500;
    s.unknown_fraction = 0.15f;
    s.scenes = 0;
  } else {
    std::string all;
    for (const auto& n : presetNames()) all += (all.empty() ? "" : ", ") + n;
    throw Error(ErrorCode::InvalidInput, "unknown preset '" + name + "' (valid: " + all + ")");
  }
  return s;
}

}  // namespace objrec::datagen
