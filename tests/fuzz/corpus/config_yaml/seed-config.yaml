recognition:
  threads: 1
  preprocess:
    use_world_transform: false
    T_world_sensor: [0, 0, 0, 0, 0, 0, 1]
    crop_enabled: false
    crop_min: [-10, -10, -10]
    crop_max: [10, 10, 10]
    voxel_size: 0.004
    outlier_mean_k: 20
    outlier_stddev: 2
    remove_plane: true
    plane_distance: 0.007
    plane_min_share: 0.15
    plane_min_extent: 0.4
    veil_cos: 0
    smooth_min_noise: 0.004
    smooth_neighbours: 32
    smooth_max_radius: 0.03
    cluster_tolerance: 0.02
    cluster_min_points: 60
    cluster_max_points: 500000
    max_clusters: 16
  features:
    voxel_size: 0.004
    normal_radius: 0.012
    keypoint_spacing: 0.008
    fpfh_surface_voxel: 0.008
    max_cluster_keypoints: 200
    fpfh_max_neighbours: 48
    fpfh_radii: [0.02]
    max_context: 0.5
  shortlist:
    enabled: true
    max_objects: 5
    views_per_object: 4
    size_margin: 0.25
    extent_trim: 0.02
  ransac:
    max_iterations: 3000
    feature_neighbours: 3
    sample_with_normals: true
    normal_tolerance_deg: 15
    edge_similarity: 0.9
    inlier_distance: 0.008
    stop_inlier_fraction: 0.8
    score_points: 200
    seed: 20240917
  icp:
    max_iterations: 30
    max_correspondence_distance: 0.01
    convergence_translation: 1e-05
    convergence_rotation_deg: 0.01
    max_points: 600
    screening_points: 250
    screening_iterations: 12
    refine_candidates: 3
    hypotheses_per_object: 2
    distinct_rotation_deg: 10
    distinct_translation: 0.01
  alternatives:
    enabled: true
    min_overlap: 0.5
    max_overlap: 0.97
    max_per_object: 4
    distinct_rotation_deg: 15
    distinct_translation: 0.01
    margin: 0.005
    revolution_min_overlap: 0.8
    sweep_step_deg: 20
    sweep_tolerance: 0.005
  scoring:
    inlier_distance: 0.005
    visibility_cell_voxels: 1.5
    decide_by: calibrated
    coverage_weight: 0.3333333
    unobserved_weight: 0.25
    accept_threshold: 0.707
    noise_inlier_factor: 3
    min_inlier_distance: 0.002
    max_inlier_distance: 0.012
    noise_radius: 0.01
  acceptance:
    bias: 0.7794967
    w_fit: 0.9750128
    w_surface: 0
    w_unobserved: -6.992158
    w_free_space: 0
    w_residual: -3.487334
    w_margin: 9.690441
    w_size: 0
    lone_margin: 0.1
  input:
    max_points: 5000000
    max_abs_coordinate: 10000
enrolment:
  voxel_size: 0.004
  outlier_mean_k: 20
  outlier_stddev: 2
  register_to_object: false
  register_min_fitness: 0.6
  min_points: 100
  veil_cos: 0
