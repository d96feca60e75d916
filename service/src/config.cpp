// The config table: every parameter is listed once below (visitConfig) with its key, unit, valid range and
// meaning. Reading, printing and validation all walk the same table, so the documentation cannot drift.
#include "objrec/config.hpp"

#include "objrec/acceptance.hpp"

#include "objrec/config_table.hpp"
#include "objrec/error.hpp"

#include <yaml-cpp/yaml.h>

namespace objrec {

namespace {

using config_table::EnumNames;
using config_table::Range;

template <class V>
void visitConfig(Config& c, V& v) {
  auto& r = c.recognition;
  v.begin("recognition", "The recognition pipeline (service, objrec-recognize, objrec-eval).");
  v.field("threads", r.threads, "", Range{0, 256}, "worker threads per request; results do not depend on it; 0 = all cores");

  v.begin("preprocess", "Scene -> object clusters (paper 003 section III).");
  auto& p = r.preprocess;
  v.field("use_world_transform", p.use_world_transform, "", {}, "apply T_world_sensor before cropping");
  v.transform("T_world_sensor", p.T_world_sensor, "pose of the sensor in the world, [tx, ty, tz, qx, qy, qz, qw]");
  v.field("crop_enabled", p.crop_enabled, "", {}, "keep only points inside [crop_min, crop_max] (world frame when transformed)");
  v.vec3("crop_min", p.crop_min, "m", "crop box corner [x, y, z]");
  v.vec3("crop_max", p.crop_max, "m", "crop box corner [x, y, z]");
  v.field("min_point_confidence", p.min_point_confidence, "", Range{0, 1},
          "drop points whose sensor confidence is below this (stereo: objrec's census matcher); clouds without one keep every point");
  v.field("voxel_size", p.voxel_size, "m", Range{0.0005, 0.05}, "scene downsampling before outlier removal");
  v.field("outlier_mean_k", p.outlier_mean_k, "", Range{0, 200}, "neighbours of statistical outlier removal; 0 disables it");
  v.field("outlier_stddev", p.outlier_stddev, "", Range{0.1, 10}, "drop points farther than mean + k * stddev from their neighbours");
  v.field("outlier_median_ratio", p.outlier_median_ratio, "", Range{0, 100},
          "... or farther than this multiple of the median (veils of mixed pixels); 0 = the first test only");
  v.field("remove_plane", p.remove_plane, "", {}, "remove the dominant plane (a table) before clustering");
  v.field("plane_distance", p.plane_distance, "m", Range{0.001, 0.1}, "plane inlier distance");
  v.field("plane_min_share", p.plane_min_share, "", Range{0, 1}, "remove the plane only if it holds this share of the points...");
  v.field("plane_min_extent", p.plane_min_extent, "m", Range{0, 100}, "...and spans this in both directions (a box face is no table)");
  v.field("veil_cos", p.veil_cos, "", Range{0, 1},
          "points whose normal makes |cos| below this with their viewing ray are veils (mixed pixels) and are removed; 0 = keep");
  v.field("smooth_min_noise", p.smooth_min_noise, "m", Range{0, 0.1},
          "when the scene's depth noise exceeds this, points are moved along their rays onto their neighbours' plane; 0 = never");
  v.field("smooth_neighbours", p.smooth_neighbours, "", Range{6, 1000}, "...onto the plane of this many neighbours in the image...");
  v.field("smooth_max_radius", p.smooth_max_radius, "m", Range{0.001, 0.2}, "...no farther than this");
  v.field("cluster_tolerance", p.cluster_tolerance, "m", Range{0.001, 0.2}, "Euclidean clustering distance, > voxel_size");
  v.field("cluster_min_points", p.cluster_min_points, "", Range{3, 1e7}, "smaller clusters are noise");
  v.field("cluster_max_points", p.cluster_max_points, "", Range{3, 1e8}, "larger clusters are split off as background");
  v.field("max_clusters", p.max_clusters, "", Range{1, 1000}, "largest clusters recognised per request");
  v.end();

  v.begin("features", "Local features of clusters and model views (paper 003 Algorithm 1, lines 5-6).");
  auto& f = r.features;
  v.field("voxel_size", f.voxel_size, "m", Range{0.0005, 0.05}, "resolution of model views and clusters");
  v.field("normal_radius", f.normal_radius, "m", Range{0.001, 0.2}, "normal estimation radius, >= 2 * voxel_size");
  v.field("keypoint_spacing", f.keypoint_spacing, "m", Range{0.0005, 0.1}, "FPFH is computed at keypoints this far apart");
  v.field("fpfh_surface_voxel", f.fpfh_surface_voxel, "m", Range{0.0005, 0.1}, "FPFH runs on the surface voxel-filtered to this (>= voxel_size)");
  v.field("max_cluster_keypoints", f.max_cluster_keypoints, "", Range{3, 1e6}, "cluster keypoints kept: the most distinctive of twice as many");
  v.field("fpfh_max_neighbours", f.fpfh_max_neighbours, "", Range{4, 1e6}, "neighbours per SPFH at most (denser neighbourhoods are thinned)");
  v.floats("fpfh_radii", f.fpfh_radii, "m", Range{0.001, 0.5}, "FPFH radius set (paper 003 Table III; test05 used 5 and 15 mm)");
  v.field("max_context", f.max_context, "m", Range{0.01, 10}, "scene points this far around a cluster at most may hold parts of its object");
  v.end();

  v.begin("shortlist", "Candidate views for RANSAC: the objects nearest by per-view global descriptors, plus the most voted by local features, after size checks.");
  auto& s = r.shortlist;
  v.field("enabled", s.enabled, "", {}, "false = every view is a candidate (the seed's exhaustive loop)");
  v.field("max_objects", s.max_objects, "", Range{1, 100000}, "objects whose views go on to RANSAC");
  v.field("views_per_object", s.views_per_object, "", Range{1, 1000}, "nearest views of each shortlisted object");
  v.field("retry_views_per_object", s.retry_views_per_object, "", Range{0, 1000},
          "a rejected cluster is aligned once more against this many nearest views of each shortlisted object, with "
          "other random streams; kept only when accepted; 0 = no second try");
  v.field("vote_objects", s.vote_objects, "", Range{0, 100000},
          "the most voted objects by the cluster's local features join the shortlist if missing (robust to a hidden part); 0 = no votes");
  v.field("vote_neighbours", s.vote_neighbours, "", Range{1, 1000},
          "model keypoints (over every view) each cluster keypoint votes with, once per object");
  v.field("vote_view_keypoints", s.vote_view_keypoints, "", Range{0, 1e6},
          "keypoints of each view that vote, evenly spread (equal say per view; 0 = all)");
  v.field("vote_approximate", s.vote_approximate, "", {},
          "search the votes with FLANN's hierarchical k-means tree (false = nanoflann's exact k-d tree)");
  v.field("vote_checks", s.vote_checks, "", Range{1, 1e6}, "leaves the k-means tree visits per cluster keypoint (more = closer to exact)");
  v.field("size_margin", s.size_margin, "", Range{0, 10}, "a cluster may exceed an object's extent by this share");
  v.field("extent_trim", s.extent_trim, "", Range{0, 0.2},
          "the cluster's extent is taken between these quantiles along each axis (stray points do not count)");
  v.end();

  v.begin("ransac", "RANSAC initial alignment from FPFH correspondences (paper 003 Algorithm 1, line 7).");
  auto& a = r.ransac;
  v.field("max_iterations", a.max_iterations, "", Range{1, 1e7}, "hypotheses per view and radius");
  v.field("retry_iterations", a.retry_iterations, "", Range{0, 1e7},
          "hypotheses per view and radius of the second try (shortlist.retry_views_per_object); 0 = max_iterations");
  v.field("confidence", a.confidence, "", Range{0, 0.999999},
          "stop once a sample of two right correspondences would have been drawn with this probability (from the "
          "share of keypoints agreeing with the best hypothesis); max_iterations stays the cap; 0 = the fixed budget");
  v.field("feature_neighbours", a.feature_neighbours, "", Range{1, 16}, "model features matched to each cluster feature");
  v.field("sample_with_normals", a.sample_with_normals, "", {}, "2 oriented correspondences per sample; false = 3 points (PCL, paper 003)");
  v.field("normal_tolerance_deg", a.normal_tolerance_deg, "deg", Range{1, 90}, "pre-rejection: the pair's normal angles must agree within this");
  v.field("edge_similarity", a.edge_similarity, "", Range{0, 1}, "pre-rejection: ratio of sampled distances in both clouds");
  v.field("inlier_distance", a.inlier_distance, "m", Range{0.0005, 0.2}, "correspondence inlier distance");
  v.field("stop_inlier_fraction", a.stop_inlier_fraction, "", Range{0, 1}, "stop early once this share of correspondences agree");
  v.field("score_points", a.score_points, "", Range{10, 1e6}, "cluster points scoring the fitness of a view's alignment");
  v.field("seed", a.seed, "", {}, "random seed; each (cluster, view, radius) gets its own stream");
  v.end();

  v.begin("icp", "ICP refinement (paper 003 Algorithm 1, line 12), point-to-plane on the object's fused model.");
  auto& i = r.icp;
  v.field("max_iterations", i.max_iterations, "", Range{0, 1000}, "iterations of the final ICP");
  v.field("max_correspondence_distance", i.max_correspondence_distance, "m", Range{0.0005, 0.5}, "pairs farther apart are ignored");
  v.field("convergence_translation", i.convergence_translation, "m", Range{0, 1}, "stop when an update moves less than this");
  v.field("convergence_rotation_deg", i.convergence_rotation_deg, "deg", Range{0, 90}, "... and rotates less than this");
  v.field("max_points", i.max_points, "", Range{10, 1e7}, "cluster points refining the winning hypothesis (evenly subsampled)");
  v.field("screening_points", i.screening_points, "", Range{10, 1e7}, "cluster points of the ICP that screens every hypothesis");
  v.field("screening_iterations", i.screening_iterations, "", Range{0, 1000}, "iterations of the screening ICP");
  v.field("refine_candidates", i.refine_candidates, "", Range{1, 1000}, "best objects (by RANSAC score) refined and verified");
  v.field("hypotheses_per_object", i.hypotheses_per_object, "", Range{1, 100}, "distinct RANSAC poses refined per object");
  v.field("distinct_rotation_deg", i.distinct_rotation_deg, "deg", Range{0, 180}, "poses of one object closer than this rotation...");
  v.field("distinct_translation", i.distinct_translation, "m", Range{0, 1}, "...and this translation are one pose");
  v.end();

  v.begin("alternatives", "Near-symmetric twins of the winning pose (hidden mug handle, spanner end for end), found by registering each model to itself.");
  auto& al = r.alternatives;
  v.field("enabled", al.enabled, "", {}, "screen the winning pose under each near-symmetry of its object");
  v.field("min_overlap", al.min_overlap, "", Range{0, 1}, "share of the model a rotation maps onto itself, to count as a near-symmetry");
  v.field("max_overlap", al.max_overlap, "", Range{0, 1}, "at or above this the rotation is an exact symmetry and is not tried");
  v.field("max_per_object", al.max_per_object, "", Range{0, 100}, "near-symmetries kept per object, most overlapping first");
  v.field("turn_step_deg", al.turn_step_deg, "deg", Range{1, 180},
          "candidate near-symmetries: turns by multiples of this about the model's principal axes (rounded to divide "
          "the full turn), each refined by ICP of the model against itself");
  v.field("normal_axes", al.normal_axes, "", {},
          "also turn about the directions the model's surface normals gather along (a box's faces; a near-cube's "
          "principal axes need not follow them)");
  v.field("distinct_rotation_deg", al.distinct_rotation_deg, "deg", Range{0, 180}, "near-symmetries closer than this rotation...");
  v.field("distinct_translation", al.distinct_translation, "m", Range{0, 1}, "...and this translation are one");
  v.field("margin", al.margin, "", Range{0, 1}, "an alternative replaces the winner only when it scores this much higher");
  v.field("revolution_min_overlap", al.revolution_min_overlap, "", Range{0, 1},
          "share of the model every twelfth of a turn about a near-symmetry's axis keeps, for a near-revolution axis");
  v.field("sweep_step_deg", al.sweep_step_deg, "deg", Range{0, 120},
          "turns of the winning pose about a near-revolution axis (a mug's body) verified in about this step "
          "(rounded to divide the full turn); 0 = off, else at least 1");
  v.field("sweep_tolerance", al.sweep_tolerance, "", Range{0, 1},
          "turns within this score of the best fit alike; the answer is the middle of their arc");
  v.end();

  v.begin("grouping", "Clusters that are parts of one object (split in depth, or by an occluder in front).");
  auto& gr = r.grouping;
  v.field("min_explained_share", gr.min_explained_share, "", Range{0, 1},
          "a cluster with this share of its points on another detection's model is a part of that object");
  v.field("join_fragments", gr.join_fragments, "", {},
          "recognise a rejected cluster again with the rejected clusters its best pose explains; kept when accepted");
  v.end();

  v.begin("primitives", "Enrolled cylinders (objrec-enroll add-primitive) tested against every cluster by seed 000's RANSAC fit; nothing runs when none is enrolled.");
  auto& pr = r.primitives;
  v.field("enabled", pr.enabled, "", {}, "test clusters against the enrolled primitives");
  v.field("radius_tolerance", pr.radius_tolerance, "m", Range{0.0001, 0.1},
          "a fitted radius within this of an enrolled cylinder's matches it (the fit searches only there)");
  v.field("length_tolerance", pr.length_tolerance, "m", Range{0, 10},
          "the visible segment may exceed an enrolled cylinder's length by this");
  v.field("inlier_distance", pr.inlier_distance, "m", Range{0.0005, 0.2},
          "a cluster point this close to the fitted surface is on it (raised to scoring.noise_inlier_factor sigmas of the depth noise, up to scoring.max_inlier_distance)");
  v.field("min_fitness", pr.min_fitness, "", Range{0, 1}, "accepted only with this share of the cluster on the fitted surface");
  v.field("accept_threshold", pr.accept_threshold, "", Range{0, 1},
          "accepted only with this decision score, fitness^(1-w) * coverage^w (w = scoring.coverage_weight)");
  v.field("view_margin", pr.view_margin, "", Range{0, 1},
          "a primitive replaces the view-based pipeline's accepted answer only with a fitness higher by this");
  v.field("min_points", pr.min_points, "", Range{20, 1e7}, "smaller clusters are not fitted");
  v.field("max_width_radii", pr.max_width_radii, "", Range{0, 1000},
          "a cluster wider (middle principal extent) than this many radii + 2 cm is not fitted to that cylinder; 0 = fit every cluster");
  v.field("fit_iterations", pr.fit_iterations, "", Range{1, 1e6}, "RANSAC hypotheses at most (seed 000 3.4)");
  v.field("fit_threshold", pr.fit_threshold, "", Range{1e-5, 10}, "eq. 8 inlier threshold of the fit (w m + (1 - w) rad)");
  v.field("fit_weight", pr.fit_weight, "", Range{0, 1}, "w of eq. 8 (1 = Euclidean only)");
  v.field("fit_score_points", pr.fit_score_points, "", Range{0, 1e7}, "cluster points scoring each hypothesis; 0 = all");
  v.field("seed", pr.seed, "", Range{0, 1e9}, "random seed of the fit (each cluster and primitive gets its own stream)");
  v.end();

  v.begin("scoring", "Fitness (paper 003 eq. 1), coverage, and the decision.");
  auto& sc = r.scoring;
  v.field("inlier_distance", sc.inlier_distance, "m", Range{0.0005, 0.2}, "delta_th of eq. 1");
  v.field("visibility_cell_voxels", sc.visibility_cell_voxels, "voxels", Range{0.5, 20}, "z-buffer cell of the visibility test");
  v.enumeration("decide_by", sc.decide_by,
                EnumNames<ScoreKind>{{"fitness", ScoreKind::Fitness}, {"coverage", ScoreKind::Coverage},
                                     {"combined", ScoreKind::Combined}, {"calibrated", ScoreKind::Calibrated}},
                "fitness | coverage | combined (= fitness^(1-w) * coverage^w) | calibrated (the acceptance model's probability)",
                "fitness, coverage, combined or calibrated");
  v.field("coverage_weight", sc.coverage_weight, "", Range{0, 1}, "w of combined; low because occlusion lowers coverage, not fitness");
  v.field("unobserved_weight", sc.unobserved_weight, "", Range{0, 1},
          "between objects, model surface with no sensor return in its direction counts this much (seen-past surface 1)");
  v.field("accept_threshold", sc.accept_threshold, "", Range{0, 1}, "below this score the cluster is 'unknown'");
  v.field("noise_inlier_factor", sc.noise_inlier_factor, "", Range{0.5, 20},
          "the evidence's inlier distance is this many sigmas of the measured noise of cluster and model...");
  v.field("min_inlier_distance", sc.min_inlier_distance, "m", Range{0.0001, 0.1}, "...at least this...");
  v.field("max_inlier_distance", sc.max_inlier_distance, "m", Range{0.0001, 0.2}, "...and at most this");
  v.field("noise_radius", sc.noise_radius, "m", Range{0.001, 0.2}, "neighbourhood of the plane fits that measure the noise");
  v.field("silhouette_cos", sc.silhouette_cos, "", Range{0, 1},
          "unobserved model surface next to cluster surface facing the sensor less than this (|cos| to its ray) is beyond the silhouette, else beyond a cut");
  v.field("seen_facing_cos", sc.seen_facing_cos, "", Range{0, 1},
          "a model view could have seen a cluster point's surface only if it faced that view's sensor at least this much (|cos| to its ray); for the seen fitness");
  v.field("normal_agreement_cos", sc.normal_agreement_cos, "", Range{-1, 1},
          "a cluster point explains the model's surface only if its normal and the model's agree this much (cos)...");
  v.field("normal_agreement_unsigned", sc.normal_agreement_unsigned, "", {},
          "...up to sign (true: a thin wall's far side, within the inlier distance, explains it too)");
  v.end();

  v.begin("acceptance",
          "The acceptance model (decide_by: calibrated): P(right object) = 1 / (1 + exp(-(bias + sum w_k x_k))) over "
          "the winning pose's evidence; refit with objrec-fit-acceptance.");
  auto& ac = r.acceptance;
  v.field("bias", ac.bias, "", Range{-1000, 1000}, "intercept");
  {
    static const char* const docs[kAcceptanceFeatures] = {
        "x = -ln(1.02 - cluster_explained): cluster points on the model's surface within the noise",
        "x = -ln(1.02 - explained): visible model surface the cluster explains",
        "x = unobserved: visible model surface with no return in its direction",
        "x = -ln(1.02 - free_space): explained / (explained + contradicted)",
        "x = residual_m / noise_m: RMS distance of the explained points, in noise sigmas (10 if none)",
        "x = margin: identity-score lead over the next object (lone_margin if none was scored)",
        "x = log10(cluster points)",
        "x = unobserved_silhouette: unobserved model surface beyond the cluster's silhouette (not behind a cut)",
        "x = -ln(1.02 - fitness): the seed's fitness, cluster points within verification.inlier_distance of the model",
        "x = -ln(1.02 - seen_fitness): the seed's fitness over the cluster points some model view could have seen"};
    static std::array<std::string, kAcceptanceFeatures> keys;
    for (std::size_t k = 0; k < kAcceptanceFeatures; ++k) {
      keys[k] = std::string("w_") + acceptanceFeatureNames()[k];
      v.field(keys[k].c_str(), ac.weights[k], "", Range{-1000, 1000}, docs[k]);
    }
  }
  v.field("lone_margin", ac.lone_margin, "", Range{0, 1}, "the margin the model is given when no other object was scored");
  v.end();

  v.begin("input", "Sanity limits for every input cloud.");
  v.field("max_points", r.input.max_points, "", Range{1, 1e9}, "larger clouds are refused");
  v.field("max_abs_coordinate", r.input.max_abs_coordinate, "m", Range{1, 1e9}, "points farther than this are treated as invalid");
  v.end();
  v.end();

  auto& e = c.enrolment;
  v.begin("enrolment", "Building model views from frames (objrec-enroll, live enrolment).");
  v.field("voxel_size", e.voxel_size, "m", Range{0.0005, 0.05}, "must match recognition.features.voxel_size");
  v.field("outlier_mean_k", e.outlier_mean_k, "", Range{0, 200}, "statistical outlier removal on the accumulated frames; 0 disables");
  v.field("outlier_stddev", e.outlier_stddev, "", Range{0.1, 10}, "outlier threshold multiplier");
  v.field("outlier_median_ratio", e.outlier_median_ratio, "", Range{0, 100},
          "... or farther than this multiple of the median (veils of mixed pixels); 0 = the first test only");
  v.field("register_to_object", e.register_to_object, "", {}, "align a new view to the object's enrolled views first");
  v.field("register_min_fitness", e.register_min_fitness, "", Range{0, 1}, "registration below this fitness is refused");
  v.field("min_points", e.min_points, "", Range{3, 1e7}, "a view with fewer points after filtering is refused");
  v.field("veil_cos", e.veil_cos, "", Range{0, 1},
          "with a known viewpoint, points whose normal makes |cos| below this with their ray are veils and are removed; 0 = keep");
  v.field("db_busy_timeout_ms", e.db_busy_timeout_ms, "ms", Range{0, 3600000},
          "live enrolment (objrec-service) waits this long for the database's write lock held by another process, then answers BUSY");
  v.field("db_max_mib", e.db_max_mib, "MiB", Range{0, 1e7},
          "live enrolment (objrec-service) may grow the database to this size; a change needing more is refused as disk full, the file unchanged; 0 = no limit");
  v.end();
}

}  // namespace

const char* toString(ScoreKind kind) {
  switch (kind) {
    case ScoreKind::Fitness: return "fitness";
    case ScoreKind::Coverage: return "coverage";
    case ScoreKind::Combined: return "combined";
    case ScoreKind::Calibrated: return "calibrated";
  }
  return "combined";
}

void validateConfig(const Config& config) {
  Config copy = config;
  config_table::Validator v;
  visitConfig(copy, v);
  const auto& r = config.recognition;
  if (r.preprocess.crop_enabled && !(r.preprocess.crop_min.array() <= r.preprocess.crop_max.array()).all())
    throw Error(ErrorCode::Config, "'recognition.preprocess.crop_min' must not exceed crop_max");
  if (r.features.normal_radius < 2 * r.features.voxel_size)
    throw Error(ErrorCode::Config, "'recognition.features.normal_radius' must be at least 2 * voxel_size");
  if (r.preprocess.cluster_tolerance <= r.preprocess.voxel_size)
    throw Error(ErrorCode::Config, "'recognition.preprocess.cluster_tolerance' must exceed preprocess.voxel_size");
  if (r.scoring.min_inlier_distance > r.scoring.max_inlier_distance)
    throw Error(ErrorCode::Config, "'recognition.scoring.min_inlier_distance' must not exceed max_inlier_distance");
  const float sweep = r.alternatives.sweep_step_deg;
  if (sweep != 0.f && sweep < 1.f)
    throw Error(ErrorCode::Config, "'recognition.alternatives.sweep_step_deg' must be 0 (off) or at least 1");
}

Config parseConfig(const std::string& yaml, const std::string& source) {
  const YAML::Node root = config_table::parseRoot(yaml, source);
  Config config;
  // `stereo:` is objrec_stereo's section, `underwater:` objrec_underwater's and `dds:` objrec_dds's, read and checked by those libraries.
  config_table::Reader reader(root, source, " (see objrec-eval print-config)", {"stereo", "underwater", "dds"});
  visitConfig(config, reader);
  reader.checkUnknown(root);
  try {
    validateConfig(config);
  } catch (const Error& e) {
    throw Error(ErrorCode::Config, source + ": " + e.what());
  }
  return config;
}

Config loadConfig(const std::string& path) { return parseConfig(config_table::readConfigFile(path), path); }

std::string configToYaml(const Config& config, bool documented) {
  Config copy = config;
  config_table::Writer w(documented);
  visitConfig(copy, w);
  return w.str();
}

}  // namespace objrec
