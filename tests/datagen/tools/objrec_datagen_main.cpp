// objrec-datagen: writes a labelled dataset folder (docs/dataset-format.md) of rendered, noisy partial views of
// procedural or real objects. A preset fills every setting; each option overrides one.
#include "objrec/datagen/dataset.hpp"
#include "objrec/datagen/presets.hpp"
#include "objrec/datagen/shapes.hpp"
#include "objrec/datagen/underwater.hpp"
#include "objrec/error.hpp"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace dg = objrec::datagen;
using objrec::Error;
using objrec::ErrorCode;

namespace {

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

/// Parses "a,b,..." into exactly `n` numbers, or throws Error(InvalidInput) naming the option.
std::vector<float> parseNumbers(const std::string& option, const std::string& text, std::size_t n) {
  std::vector<float> v;
  for (const auto& item : splitList(text)) {
    try {
      std::size_t used = 0;
      v.push_back(std::stof(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw Error(ErrorCode::InvalidInput, option + ": '" + item + "' is not a number");
    }
  }
  if (v.size() != n) throw Error(ErrorCode::InvalidInput, option + " expects " + std::to_string(n) + " comma-separated numbers");
  return v;
}

void listShapes() {
  std::printf("catalogue shapes (append _v<k> for a variant with jittered dimensions, e.g. mug_v3):\n");
  for (const auto& s : dg::shapeCatalogue()) std::printf("  %-18s %s\n", s.name.c_str(), s.description.c_str());
  std::printf("noise levels:");
  for (const auto& n : dg::noiseLevelNames()) std::printf(" %s", n.c_str());
  std::printf("\npresets:");
  for (const auto& n : dg::presetNames()) std::printf(" %s", n.c_str());
  std::printf("\nunderwater image sets: --preset underwater [--turbidity clear|1|2|3[,...]]\n");
  std::printf("real meshes: any NAME.off / NAME.stl in --meshes DIR (see tests/datagen/fetch-meshes.sh)\n");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"objrec-datagen: render a labelled recognition dataset (models/, queries/, queries.csv, dataset.json)"};
  std::string out, preset = "demo", objects, unknown, noise, model_noise, meshes;
  std::string mesh_size, view_radius, view_elevation, query_distance, query_elevation, scene_objects, camera;
  std::string scene_distance, scene_elevation, scene_area, table_size;
  std::vector<std::string> noise_params;
  std::optional<int> views, frames, queries, scenes, min_points;
  std::optional<std::uint64_t> seed;
  std::optional<float> unknown_fraction, voxel, variation, query_roll, query_offset, view_jitter, scene_visible, scene_gap;
  bool list = false, force = false, quiet = false, mono = false;
  // --preset underwater: image sets (docs/dataset-format.md, "Image datasets").
  std::string turbidity = "clear", distance, radius_range, length_range, box_sides, elevation;
  std::optional<int> images;
  std::optional<float> negatives, boxes;
  app.add_option("--out", out, "output dataset folder (created; must be empty unless --force)");
  app.add_option("--preset", preset, "demo | test-small | benchmark | benchmark-1000 | scenes | near-confusers | wide | underwater (default demo)");
  app.add_option("--objects", objects, "enrolled objects, comma-separated: catalogue shapes or mesh names in --meshes");
  app.add_option("--unknown", unknown, "objects that are not enrolled (queries labelled 'unknown'); 'none' for none");
  app.add_option("--views", views, "model views per enrolled object");
  app.add_option("--frames", frames, "noisy frames accumulated per model view");
  app.add_option("--queries", queries, "isolated queries (enrolled and unknown objects together)");
  app.add_option("--scenes", scenes, "table-top scene queries with several objects");
  app.add_option("--noise", noise, "clean|stereo|turbid1|turbid2|turbid3, or a list cycled over the queries");
  app.add_option("--model-noise", model_noise, "noise level of the model views (default: the first --noise level)");
  app.add_option("--seed", seed, "random seed; the same seed gives byte-identical output");
  app.add_option("--meshes", meshes, "folder with real meshes (.off/.stl), e.g. from fetch-meshes.sh");
  app.add_option("--unknown-fraction", unknown_fraction, "share of queries showing unknown objects, 0..1");
  app.add_option("--voxel", voxel, "voxel filter of model views [m], 0 = off");
  app.add_option("--variation", variation, "dimension jitter of _v<k> variants, 0..0.5");
  app.add_option("--mesh-size", mesh_size, "MIN,MAX largest extent of real meshes [m]");
  app.add_option("--view-radius", view_radius, "MIN,MAX camera distance for model views [m]");
  app.add_option("--view-elevation", view_elevation, "MIN,MAX camera elevation for model views [deg]");
  app.add_option("--query-distance", query_distance, "MIN,MAX object depth in isolated queries [m]");
  app.add_option("--query-elevation", query_elevation, "MIN,MAX viewing elevation in isolated queries [deg]");
  app.add_option("--query-roll", query_roll, "max camera roll in isolated queries [deg]");
  app.add_option("--query-offset", query_offset, "object centre within this share of the half-image from the centre, 0..1");
  app.add_option("--view-jitter", view_jitter, "random offset of model viewpoints, share of their spacing, 0..1");
  app.add_option("--scene-objects", scene_objects, "MIN,MAX objects per scene");
  app.add_option("--scene-distance", scene_distance, "MIN,MAX camera distance to the table centre in scenes [m]");
  app.add_option("--scene-elevation", scene_elevation, "MIN,MAX camera elevation above the table in scenes [deg]");
  app.add_option("--scene-area", scene_area, "X,Y rectangle on the table holding the objects' centres [m]");
  app.add_option("--table-size", table_size, "X,Y size of the table plane [m]");
  app.add_option("--scene-min-visible", scene_visible, "re-draw a scene until every object shows this share, 0..1");
  app.add_option("--scene-gap", scene_gap, "minimum gap between objects' footprints in scenes [m]");
  app.add_option("--noise-param", noise_params, "KEY=VALUE override of a noise field for every level (repeatable), "
                                                "e.g. outlier_fraction=0.01")->delimiter(',');
  app.add_option("--min-points", min_points, "re-draw an isolated query's pose when it has fewer points");
  app.add_option("--camera", camera, "W,H,FX,FY,CX,CY pinhole camera (default 640,480,525,525,319.5,239.5)");
  app.add_option("--turbidity", turbidity, "underwater: clear|1|2|3 (turbid1..3), or a list: one sub-folder OUT/LEVEL per level");
  app.add_option("--images", images, "underwater: frames per level (default 100)");
  app.add_option("--negatives", negatives, "underwater: share of frames without a target, 0..1 (default 0.15)");
  app.add_option("--boxes", boxes, "underwater: share of frames whose target is a box, 0..1 (default 0.25; the rest are pipes)");
  app.add_option("--distance", distance, "underwater: MIN,MAX camera to target distance [m] (default 1,2)");
  app.add_option("--elevation", elevation, "underwater: MIN,MAX viewing angle above the seabed [deg] (default 35,75)");
  app.add_option("--radius", radius_range, "underwater: MIN,MAX pipe radius [m] (default 0.04,0.06)");
  app.add_option("--length", length_range, "underwater: MIN,MAX pipe length [m] (default 1,3)");
  app.add_option("--box-sides", box_sides, "underwater: MIN,MAX box side [m] (default 0.15,0.35)");
  bool depth = false;
  app.add_flag("--depth", depth, "underwater: also write <frame>.depth.tiff, the left camera's true z [m] (float32)");
  app.add_flag("--mono", mono, "underwater: left images only (no .right.png, no stereo.yaml)");
  app.add_flag("--force", force, "replace the dataset in a non-empty --out folder");
  app.add_flag("--quiet", quiet, "no progress output");
  app.add_flag("--list-shapes", list, "list catalogue shapes, noise levels and presets, then exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return objrec::exitCodeFor(ErrorCode::InvalidInput);
  }
  if (list) {
    listShapes();
    return 0;
  }
  try {
    if (out.empty()) throw Error(ErrorCode::InvalidInput, "--out DIR is required");
    if (preset == "underwater") {
      dg::UnderwaterSpec u;
      u.camera.fx = u.camera.fy = 800.f;
      if (images) u.images = *images;
      if (negatives) u.negative_fraction = *negatives;
      if (boxes) u.box_fraction = *boxes;
      if (seed) u.seed = *seed;
      u.stereo = !mono;
      u.depth = depth;
      auto range = [&](const std::string& opt, const std::string& text, float& lo, float& hi) {
        if (text.empty()) return;
        const auto v = parseNumbers(opt, text, 2);
        lo = v[0], hi = v[1];
      };
      range("--distance", distance, u.distance_min_m, u.distance_max_m);
      range("--elevation", elevation, u.elevation_min_deg, u.elevation_max_deg);
      range("--radius", radius_range, u.radius_min_m, u.radius_max_m);
      range("--length", length_range, u.length_min_m, u.length_max_m);
      range("--box-sides", box_sides, u.box_side_min_m, u.box_side_max_m);
      if (!camera.empty()) {
        const auto v = parseNumbers("--camera", camera, 6);
        u.camera.width = static_cast<int>(v[0]), u.camera.height = static_cast<int>(v[1]);
        u.camera.fx = v[2], u.camera.fy = v[3], u.camera.cx = v[4], u.camera.cy = v[5];
      }
      const std::vector<std::string> levels = splitList(turbidity);
      if (levels.empty()) throw Error(ErrorCode::InvalidInput, "--turbidity needs a level (clear, 1, 2, 3)");
      for (const auto& l : levels) {
        u.water = l;
        dg::validateUnderwaterSpec(u);  // every level before writing anything
      }
      for (const auto& l : levels) {
        u.water = l;
        const std::string dir = levels.size() == 1 ? out : out + "/" + dg::waterLevel(l).name;
        const dg::UnderwaterSummary s = dg::generateUnderwaterDataset(u, dir, force);
        if (!quiet)
          std::fprintf(stderr, "wrote %zu frames (%zu pipes, %zu boxes, %zu negatives), water %s, to %s in %.1f s\n", s.frames,
                       s.pipes, s.boxes, s.negatives, dg::waterLevel(l).name.c_str(), dir.c_str(), s.seconds);
      }
      return 0;
    }
    dg::DatasetSpec spec = dg::presetSpec(preset, meshes);
    if (!objects.empty()) spec.objects = splitList(objects);
    if (!unknown.empty()) spec.unknown = unknown == "none" ? std::vector<std::string>{} : splitList(unknown);
    if (views) spec.views = *views;
    if (frames) spec.frames = *frames;
    if (queries) spec.queries = *queries;
    if (scenes) spec.scenes = *scenes;
    if (!noise.empty()) spec.noise = splitList(noise);
    if (!model_noise.empty()) spec.model_noise = model_noise;
    if (seed) spec.seed = *seed;
    if (unknown_fraction) spec.unknown_fraction = *unknown_fraction;
    if (voxel) spec.voxel_m = *voxel;
    if (variation) spec.shape_variation = *variation;
    if (min_points) spec.min_query_points = *min_points;
    if (query_roll) spec.query_pose.roll_max_deg = *query_roll;
    if (query_offset) spec.query_pose.image_offset = *query_offset;
    if (view_jitter) spec.view_sphere.jitter = *view_jitter;
    if (scene_visible) spec.scene.min_visible_fraction = *scene_visible;
    if (scene_gap) spec.scene.gap_m = *scene_gap;
    for (const auto& kv : noise_params) {
      const auto eq = kv.find('=');
      if (eq == std::string::npos) throw Error(ErrorCode::InvalidInput, "--noise-param expects KEY=VALUE, got '" + kv + "'");
      spec.noise_overrides.emplace_back(kv.substr(0, eq), parseNumbers("--noise-param " + kv.substr(0, eq), kv.substr(eq + 1), 1)[0]);
    }
    if (!scene_distance.empty()) {
      const auto v = parseNumbers("--scene-distance", scene_distance, 2);
      spec.scene.camera_distance_min_m = v[0], spec.scene.camera_distance_max_m = v[1];
    }
    if (!scene_elevation.empty()) {
      const auto v = parseNumbers("--scene-elevation", scene_elevation, 2);
      spec.scene.camera_elevation_min_deg = v[0], spec.scene.camera_elevation_max_deg = v[1];
    }
    if (!scene_area.empty()) {
      const auto v = parseNumbers("--scene-area", scene_area, 2);
      spec.scene.area_x_m = v[0], spec.scene.area_y_m = v[1];
    }
    if (!table_size.empty()) {
      const auto v = parseNumbers("--table-size", table_size, 2);
      spec.scene.table_x_m = v[0], spec.scene.table_y_m = v[1];
    }
    if (!mesh_size.empty()) {
      const auto v = parseNumbers("--mesh-size", mesh_size, 2);
      spec.mesh_size_min_m = v[0], spec.mesh_size_max_m = v[1];
    }
    if (!view_radius.empty()) {
      const auto v = parseNumbers("--view-radius", view_radius, 2);
      spec.view_sphere.radius_min_m = v[0], spec.view_sphere.radius_max_m = v[1];
    }
    if (!view_elevation.empty()) {
      const auto v = parseNumbers("--view-elevation", view_elevation, 2);
      spec.view_sphere.elevation_min_deg = v[0], spec.view_sphere.elevation_max_deg = v[1];
    }
    if (!query_distance.empty()) {
      const auto v = parseNumbers("--query-distance", query_distance, 2);
      spec.query_pose.distance_min_m = v[0], spec.query_pose.distance_max_m = v[1];
    }
    if (!query_elevation.empty()) {
      const auto v = parseNumbers("--query-elevation", query_elevation, 2);
      spec.query_pose.elevation_min_deg = v[0], spec.query_pose.elevation_max_deg = v[1];
    }
    if (!scene_objects.empty()) {
      const auto v = parseNumbers("--scene-objects", scene_objects, 2);
      spec.scene.objects_min = static_cast<int>(v[0]), spec.scene.objects_max = static_cast<int>(v[1]);
    }
    if (!camera.empty()) {
      const auto v = parseNumbers("--camera", camera, 6);
      spec.camera.width = static_cast<int>(v[0]), spec.camera.height = static_cast<int>(v[1]);
      spec.camera.fx = v[2], spec.camera.fy = v[3], spec.camera.cx = v[4], spec.camera.cy = v[5];
    }
    dg::validateSpec(spec);  // before announcing anything
    if (!quiet)
      std::fprintf(stderr, "objrec-datagen: preset %s, %zu objects + %zu unknown, %d views x %d frames, %d queries, %d scenes -> %s\n",
                   spec.preset.c_str(), spec.objects.size(), spec.unknown.size(), spec.views, spec.frames, spec.queries,
                   spec.scenes, out.c_str());
    std::size_t last_decile = 0;
    const dg::ProgressFn progress = [&](std::size_t done, std::size_t total) {
      const std::size_t decile = done * 10 / total;
      if (quiet || total < 200 || decile == last_decile) return;  // short runs stay silent
      last_decile = decile;
      std::fprintf(stderr, "  %3zu %% (%zu / %zu items)\n", decile * 10, done, total);
    };
    const dg::DatasetSummary s = dg::generateDataset(spec, out, force, progress);
    if (!quiet)
      std::fprintf(stderr, "wrote %zu model views of %zu objects, %zu isolated queries (%zu unknown), %zu scenes "
                           "(%zu rows) in %.1f s\n",
                   s.model_views, s.model_objects, s.isolated_queries, s.unknown_queries, s.scenes, s.query_rows, s.seconds);
    return 0;
  } catch (const Error& e) {
    std::fprintf(stderr, "objrec-datagen: %s: %s\n", objrec::toString(e.code()), e.what());
    return objrec::exitCodeFor(e.code());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "objrec-datagen: internal error: %s\n", e.what());
    return objrec::exitCodeFor(ErrorCode::Internal);
  }
}
