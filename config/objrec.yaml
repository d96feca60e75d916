# The recognition pipeline (service, objrec-recognize, objrec-eval).
recognition:
  # worker threads per request; results do not depend on it; 0 = all cores (range 0 .. 256)
  threads: 1
  # Scene -> object clusters (paper 003 section III).
  preprocess:
    # apply T_world_sensor before cropping
    use_world_transform: false
    # pose of the sensor in the world, [tx, ty, tz, qx, qy, qz, qw]
    T_world_sensor: [0, 0, 0, 0, 0, 0, 1]
    # keep only points inside [crop_min, crop_max] (world frame when transformed)
    crop_enabled: false
    # crop box corner [x, y, z] [m]
    crop_min: [-10, -10, -10]
    # crop box corner [x, y, z] [m]
    crop_max: [10, 10, 10]
    # drop points whose sensor confidence is below this (stereo: objrec's census matcher); clouds without one keep every point (range 0 .. 1)
    min_point_confidence: 0.02
    # scene downsampling before outlier removal [m] (range 0.0005 .. 0.05)
    voxel_size: 0.004
    # neighbours of statistical outlier removal; 0 disables it (range 0 .. 200)
    outlier_mean_k: 20
    # drop points farther than mean + k * stddev from their neighbours (range 0.1 .. 10)
    outlier_stddev: 2
    # ... or farther than this multiple of the median (veils of mixed pixels); 0 = the first test only (range 0 .. 100)
    outlier_median_ratio: 3
    # remove the dominant plane (a table) before clustering
    remove_plane: true
    # plane inlier distance [m] (range 0.001 .. 0.1)
    plane_distance: 0.007
    # remove the plane only if it holds this share of the points... (range 0 .. 1)
    plane_min_share: 0.15
    # ...and spans this in both directions (a box face is no table) [m] (range 0 .. 100)
    plane_min_extent: 0.4
    # points whose normal makes |cos| below this with their viewing ray are veils (mixed pixels) and are removed; 0 = keep (range 0 .. 1)
    veil_cos: 0
    # when the scene's depth noise exceeds this, points are moved along their rays onto their neighbours' plane; 0 = never [m] (range 0 .. 0.1)
    smooth_min_noise: 0.004
    # ...onto the plane of this many neighbours in the image... (range 6 .. 1000)
    smooth_neighbours: 32
    # ...no farther than this [m] (range 0.001 .. 0.2)
    smooth_max_radius: 0.03
    # Euclidean clustering distance, > voxel_size [m] (range 0.001 .. 0.2)
    cluster_tolerance: 0.02
    # smaller clusters are noise (range 3 .. 1e+07)
    cluster_min_points: 60
    # larger clusters are split off as background (range 3 .. 1e+08)
    cluster_max_points: 500000
    # largest clusters recognised per request (range 1 .. 1000)
    max_clusters: 16
  # Local features of clusters and model views (paper 003 Algorithm 1, lines 5-6).
  features:
    # resolution of model views and clusters [m] (range 0.0005 .. 0.05)
    voxel_size: 0.004
    # normal estimation radius, >= 2 * voxel_size [m] (range 0.001 .. 0.2)
    normal_radius: 0.012
    # FPFH is computed at keypoints this far apart [m] (range 0.0005 .. 0.1)
    keypoint_spacing: 0.008
    # FPFH runs on the surface voxel-filtered to this (>= voxel_size) [m] (range 0.0005 .. 0.1)
    fpfh_surface_voxel: 0.008
    # cluster keypoints kept: the most distinctive of twice as many (range 3 .. 1000000)
    max_cluster_keypoints: 200
    # neighbours per SPFH at most (denser neighbourhoods are thinned) (range 4 .. 1000000)
    fpfh_max_neighbours: 48
    # FPFH radius set (paper 003 Table III; test05 used 5 and 15 mm) [m] (range 0.001 .. 0.5)
    fpfh_radii: [0.02]
    # scene points this far around a cluster at most may hold parts of its object [m] (range 0.01 .. 10)
    max_context: 0.5
  # Candidate views for RANSAC: the objects nearest by per-view global descriptors, plus the most voted by local features, after size checks.
  shortlist:
    # false = every view is a candidate (the seed's exhaustive loop)
    enabled: true
    # objects whose views go on to RANSAC (range 1 .. 100000)
    max_objects: 5
    # nearest views of each shortlisted object (range 1 .. 1000)
    views_per_object: 4
    # a rejected cluster is aligned once more against this many nearest views of each shortlisted object, with other random streams; kept only when accepted; 0 = no second try (range 0 .. 1000)
    retry_views_per_object: 0
    # the most voted objects by the cluster's local features join the shortlist if missing (robust to a hidden part); 0 = no votes (range 0 .. 100000)
    vote_objects: 2
    # model keypoints (over every view) each cluster keypoint votes with, once per object (range 1 .. 1000)
    vote_neighbours: 8
    # keypoints of each view that vote, evenly spread (equal say per view; 0 = all) (range 0 .. 1000000)
    vote_view_keypoints: 200
    # search the votes with FLANN's hierarchical k-means tree (false = nanoflann's exact k-d tree)
    vote_approximate: true
    # leaves the k-means tree visits per cluster keypoint (more = closer to exact) (range 1 .. 1000000)
    vote_checks: 64
    # a cluster may exceed an object's extent by this share (range 0 .. 10)
    size_margin: 0.25
    # the cluster's extent is taken between these quantiles along each axis (stray points do not count) (range 0 .. 0.2)
    extent_trim: 0.02
  # RANSAC initial alignment from FPFH correspondences (paper 003 Algorithm 1, line 7).
  ransac:
    # hypotheses per view and radius (range 1 .. 1e+07)
    max_iterations: 3000
    # hypotheses per view and radius of the second try (shortlist.retry_views_per_object); 0 = max_iterations (range 0 .. 1e+07)
    retry_iterations: 0
    # stop once a sample of two right correspondences would have been drawn with this probability (from the share of keypoints agreeing with the best hypothesis); max_iterations stays the cap; 0 = the fixed budget (range 0 .. 0.999999)
    confidence: 0
    # model features matched to each cluster feature (range 1 .. 16)
    feature_neighbours: 3
    # 2 oriented correspondences per sample; false = 3 points (PCL, paper 003)
    sample_with_normals: true
    # pre-rejection: the pair's normal angles must agree within this [deg] (range 1 .. 90)
    normal_tolerance_deg: 15
    # pre-rejection: ratio of sampled distances in both clouds (range 0 .. 1)
    edge_similarity: 0.9
    # correspondence inlier distance [m] (range 0.0005 .. 0.2)
    inlier_distance: 0.008
    # stop early once this share of correspondences agree (range 0 .. 1)
    stop_inlier_fraction: 0.8
    # cluster points scoring the fitness of a view's alignment (range 10 .. 1000000)
    score_points: 200
    # random seed; each (cluster, view, radius) gets its own stream
    seed: 20240917
  # ICP refinement (paper 003 Algorithm 1, line 12), point-to-plane on the object's fused model.
  icp:
    # iterations of the final ICP (range 0 .. 1000)
    max_iterations: 30
    # pairs farther apart are ignored [m] (range 0.0005 .. 0.5)
    max_correspondence_distance: 0.01
    # stop when an update moves less than this [m] (range 0 .. 1)
    convergence_translation: 1e-05
    # ... and rotates less than this [deg] (range 0 .. 90)
    convergence_rotation_deg: 0.01
    # cluster points refining the winning hypothesis (evenly subsampled) (range 10 .. 1e+07)
    max_points: 600
    # cluster points of the ICP that screens every hypothesis (range 10 .. 1e+07)
    screening_points: 250
    # iterations of the screening ICP (range 0 .. 1000)
    screening_iterations: 12
    # best objects (by RANSAC score) refined and verified (range 1 .. 1000)
    refine_candidates: 3
    # distinct RANSAC poses refined per object (range 1 .. 100)
    hypotheses_per_object: 2
    # poses of one object closer than this rotation... [deg] (range 0 .. 180)
    distinct_rotation_deg: 10
    # ...and this translation are one pose [m] (range 0 .. 1)
    distinct_translation: 0.01
  # Near-symmetric twins of the winning pose (hidden mug handle, spanner end for end), found by registering each model to itself.
  alternatives:
    # screen the winning pose under each near-symmetry of its object
    enabled: true
    # share of the model a rotation maps onto itself, to count as a near-symmetry (range 0 .. 1)
    min_overlap: 0.5
    # at or above this the rotation is an exact symmetry and is not tried (range 0 .. 1)
    max_overlap: 0.97
    # near-symmetries kept per object, most overlapping first (range 0 .. 100)
    max_per_object: 4
    # candidate near-symmetries: turns by multiples of this about the model's principal axes (rounded to divide the full turn), each refined by ICP of the model against itself [deg] (range 1 .. 180)
    turn_step_deg: 60
    # also turn about the directions the model's surface normals gather along (a box's faces; a near-cube's principal axes need not follow them)
    normal_axes: false
    # near-symmetries closer than this rotation... [deg] (range 0 .. 180)
    distinct_rotation_deg: 15
    # ...and this translation are one [m] (range 0 .. 1)
    distinct_translation: 0.01
    # an alternative replaces the winner only when it scores this much higher (range 0 .. 1)
    margin: 0.005
    # share of the model every twelfth of a turn about a near-symmetry's axis keeps, for a near-revolution axis (range 0 .. 1)
    revolution_min_overlap: 0.8
    # turns of the winning pose about a near-revolution axis (a mug's body) verified in about this step (rounded to divide the full turn); 0 = off, else at least 1 [deg] (range 0 .. 120)
    sweep_step_deg: 20
    # turns within this score of the best fit alike; the answer is the middle of their arc (range 0 .. 1)
    sweep_tolerance: 0.005
  # Clusters that are parts of one object (split in depth, or by an occluder in front).
  grouping:
    # a cluster with this share of its points on another detection's model is a part of that object (range 0 .. 1)
    min_explained_share: 0.8
    # recognise a rejected cluster again with the rejected clusters its best pose explains; kept when accepted
    join_fragments: true
  # Enrolled cylinders (objrec-enroll add-primitive) tested against every cluster by seed 000's RANSAC fit; nothing runs when none is enrolled.
  primitives:
    # test clusters against the enrolled primitives
    enabled: true
    # a fitted radius within this of an enrolled cylinder's matches it (the fit searches only there) [m] (range 0.0001 .. 0.1)
    radius_tolerance: 0.004
    # the visible segment may exceed an enrolled cylinder's length by this [m] (range 0 .. 10)
    length_tolerance: 0.02
    # a cluster point this close to the fitted surface is on it (raised to scoring.noise_inlier_factor sigmas of the depth noise, up to scoring.max_inlier_distance) [m] (range 0.0005 .. 0.2)
    inlier_distance: 0.005
    # accepted only with this share of the cluster on the fitted surface (range 0 .. 1)
    min_fitness: 0.78
    # accepted only with this decision score, fitness^(1-w) * coverage^w (w = scoring.coverage_weight) (range 0 .. 1)
    accept_threshold: 0.8
    # a primitive replaces the view-based pipeline's accepted answer only with a fitness higher by this (range 0 .. 1)
    view_margin: 0.1
    # smaller clusters are not fitted (range 20 .. 1e+07)
    min_points: 60
    # a cluster wider (middle principal extent) than this many radii + 2 cm is not fitted to that cylinder; 0 = fit every cluster (range 0 .. 1000)
    max_width_radii: 3
    # RANSAC hypotheses at most (seed 000 3.4) (range 1 .. 1000000)
    fit_iterations: 500
    # eq. 8 inlier threshold of the fit (w m + (1 - w) rad) (range 1e-05 .. 10)
    fit_threshold: 0.01
    # w of eq. 8 (1 = Euclidean only) (range 0 .. 1)
    fit_weight: 0.9
    # cluster points scoring each hypothesis; 0 = all (range 0 .. 1e+07)
    fit_score_points: 1000
    # random seed of the fit (each cluster and primitive gets its own stream) (range 0 .. 1e+09)
    seed: 1
  # Fitness (paper 003 eq. 1), coverage, and the decision.
  scoring:
    # delta_th of eq. 1 [m] (range 0.0005 .. 0.2)
    inlier_distance: 0.005
    # z-buffer cell of the visibility test [voxels] (range 0.5 .. 20)
    visibility_cell_voxels: 1.5
    # fitness | coverage | combined (= fitness^(1-w) * coverage^w) | calibrated (the acceptance model's probability)
    decide_by: calibrated
    # w of combined; low because occlusion lowers coverage, not fitness (range 0 .. 1)
    coverage_weight: 0.3333333
    # between objects, model surface with no sensor return in its direction counts this much (seen-past surface 1) (range 0 .. 1)
    unobserved_weight: 0.25
    # below this score the cluster is 'unknown' (range 0 .. 1)
    accept_threshold: 0.707
    # the evidence's inlier distance is this many sigmas of the measured noise of cluster and model... (range 0.5 .. 20)
    noise_inlier_factor: 3
    # ...at least this... [m] (range 0.0001 .. 0.1)
    min_inlier_distance: 0.002
    # ...and at most this [m] (range 0.0001 .. 0.2)
    max_inlier_distance: 0.012
    # neighbourhood of the plane fits that measure the noise [m] (range 0.001 .. 0.2)
    noise_radius: 0.01
    # unobserved model surface next to cluster surface facing the sensor less than this (|cos| to its ray) is beyond the silhouette, else beyond a cut (range 0 .. 1)
    silhouette_cos: 0.5
    # a model view could have seen a cluster point's surface only if it faced that view's sensor at least this much (|cos| to its ray); for the seen fitness (range 0 .. 1)
    seen_facing_cos: 0.5
    # a cluster point explains the model's surface only if its normal and the model's agree this much (cos)... (range -1 .. 1)
    normal_agreement_cos: 0.5
    # ...up to sign (true: a thin wall's far side, within the inlier distance, explains it too)
    normal_agreement_unsigned: true
  # The acceptance model (decide_by: calibrated): P(right object) = 1 / (1 + exp(-(bias + sum w_k x_k))) over the winning pose's evidence; refit with objrec-fit-acceptance.
  acceptance:
    # intercept (range -1000 .. 1000)
    bias: 0.7794967
    # x = -ln(1.02 - cluster_explained): cluster points on the model's surface within the noise (range -1000 .. 1000)
    w_fit: 0.9750128
    # x = -ln(1.02 - explained): visible model surface the cluster explains (range -1000 .. 1000)
    w_surface: 0
    # x = unobserved: visible model surface with no return in its direction (range -1000 .. 1000)
    w_unobserved: -6.992158
    # x = -ln(1.02 - free_space): explained / (explained + contradicted) (range -1000 .. 1000)
    w_free_space: 0
    # x = residual_m / noise_m: RMS distance of the explained points, in noise sigmas (10 if none) (range -1000 .. 1000)
    w_residual: -3.487334
    # x = margin: identity-score lead over the next object (lone_margin if none was scored) (range -1000 .. 1000)
    w_margin: 9.690441
    # x = log10(cluster points) (range -1000 .. 1000)
    w_size: 0
    # x = unobserved_silhouette: unobserved model surface beyond the cluster's silhouette (not behind a cut) (range -1000 .. 1000)
    w_silhouette: 0
    # x = -ln(1.02 - fitness): the seed's fitness, cluster points within verification.inlier_distance of the model (range -1000 .. 1000)
    w_seed_fit: 0
    # x = -ln(1.02 - seen_fitness): the seed's fitness over the cluster points some model view could have seen (range -1000 .. 1000)
    w_seen_fit: 0
    # the margin the model is given when no other object was scored (range 0 .. 1)
    lone_margin: 0.1
  # Sanity limits for every input cloud.
  input:
    # larger clouds are refused (range 1 .. 1e+09)
    max_points: 5000000
    # points farther than this are treated as invalid [m] (range 1 .. 1e+09)
    max_abs_coordinate: 10000
# Building model views from frames (objrec-enroll, live enrolment).
enrolment:
  # must match recognition.features.voxel_size [m] (range 0.0005 .. 0.05)
  voxel_size: 0.004
  # statistical outlier removal on the accumulated frames; 0 disables (range 0 .. 200)
  outlier_mean_k: 20
  # outlier threshold multiplier (range 0.1 .. 10)
  outlier_stddev: 2
  # ... or farther than this multiple of the median (veils of mixed pixels); 0 = the first test only (range 0 .. 100)
  outlier_median_ratio: 0
  # align a new view to the object's enrolled views first
  register_to_object: false
  # registration below this fitness is refused (range 0 .. 1)
  register_min_fitness: 0.6
  # a view with fewer points after filtering is refused (range 3 .. 1e+07)
  min_points: 100
  # with a known viewpoint, points whose normal makes |cos| below this with their ray are veils and are removed; 0 = keep (range 0 .. 1)
  veil_cos: 0
  # live enrolment (objrec-service) waits this long for the database's write lock held by another process, then answers BUSY [ms] (range 0 .. 3.6e+06)
  db_busy_timeout_ms: 5000
  # live enrolment (objrec-service) may grow the database to this size; a change needing more is refused as disk full, the file unchanged; 0 = no limit [MiB] (range 0 .. 1e+07)
  db_max_mib: 0
# Stereo pairs and depth images -> organized cloud in the world frame (objrec_stereo).
stereo:
  # Dense matching of the rectified pair (ROS stereo_image_proc names; paper 003 Table I).
  matcher:
    # bm = block matching (cv::StereoBM), sgbm = semi-global (cv::StereoSGBM), accurate / fast = objrec's census + semi-global matcher with the `accurate:` / `fast:` settings
    algorithm: bm
    # BM: x-Sobel prefilter normalisation window, odd [px] (range 5 .. 255)
    prefilter_size: 9
    # prefiltered values are clipped to [-cap, cap] (range 1 .. 63)
    prefilter_cap: 31
    # matching window, odd (BM: >= 5) [px] (range 1 .. 255)
    correlation_window_size: 15
    # smallest disparity searched [px] (range -2048 .. 2048)
    min_disparity: 0
    # number of disparities searched, a multiple of 16 [px] (range 16 .. 2048)
    disparity_range: 128
    # best cost must beat the second best by this margin [%] (range 0 .. 100)
    uniqueness_ratio: 15
    # BM: windows with less texture are invalid (range 0 .. 10000)
    texture_threshold: 9
    # disparity blobs smaller than this are removed; 0 disables [px] (range 0 .. 10000)
    speckle_size: 90
    # disparity step that still joins a speckle blob [px] (range 0 .. 31)
    speckle_range: 4
    # OpenCV's internal left-right check; < 0 disables (BM) [px] (range -1 .. 1000)
    disp12_max_diff: -1
    # SGBM: sgbm (5 paths) | hh (8 paths, full DP) | sgbm_3way | hh4
    sgbm_mode: sgbm
    # SGBM: penalty of a disparity change of 1 between neighbours (range 0 .. 1e+07)
    P1: 200
    # SGBM: penalty of larger disparity changes, > P1 (range 0 .. 1e+07)
    P2: 400
  # algorithm: accurate: census cost, semi-global aggregation, left-right check, sub-pixel, hole filling.
  accurate:
    # census window width, odd (width x height <= 65) [px] (range 3 .. 9)
    census_width: 9
    # census window height, odd [px] (range 3 .. 9)
    census_height: 7
    # Hamming costs averaged over this square, odd (1 = none) [px] (range 1 .. 9)
    cost_window: 3
    # aggregation directions: 4 or 8 (range 4 .. 8)
    paths: 8
    # penalty of a disparity step of 1, in census bits [bits] (range 0 .. 500)
    P1: 14
    # penalty of larger steps, in census bits, > P1 [bits] (range 0 .. 500)
    P2: 80
    # P2 shrinks as P2 * e / (e + |dI|) across intensity steps; 0 = constant [grey] (range 0 .. 255)
    p2_edge: 16
    # best cost must beat every non-neighbouring cost by this margin [%] (range 0 .. 100)
    uniqueness_ratio: 5
    # left-right check tolerance; < 0 disables [px] (range -1 .. 64)
    lr_max_diff: 1
    # parabola through the aggregated costs around the winner
    subpixel: true
    # disparity blobs smaller than this are removed; 0 disables [px] (range 0 .. 100000)
    speckle_size: 100
    # disparity step that still joins a speckle blob [px] (range 0 .. 64)
    speckle_range: 2
    # fill holes: background of the row, then an image-guided weighted median
    fill_holes: true
    # radius of that weighted median; 0 = none [px] (range 0 .. 50)
    fill_median_radius: 7
    # colour sensitivity of that median (range 0.1 .. 1000)
    fill_median_sigma: 25.5
    # 1 = match at full resolution, 2 = at half resolution (range 1 .. 2)
    downscale: 1
  # algorithm: fast: the same matcher at half resolution with 4 paths (the robot's mode).
  fast:
    # census window width, odd (width x height <= 65) [px] (range 3 .. 9)
    census_width: 7
    # census window height, odd [px] (range 3 .. 9)
    census_height: 5
    # Hamming costs averaged over this square, odd (1 = none) [px] (range 1 .. 9)
    cost_window: 1
    # aggregation directions: 4 or 8 (range 4 .. 8)
    paths: 4
    # penalty of a disparity step of 1, in census bits [bits] (range 0 .. 500)
    P1: 14
    # penalty of larger steps, in census bits, > P1 [bits] (range 0 .. 500)
    P2: 80
    # P2 shrinks as P2 * e / (e + |dI|) across intensity steps; 0 = constant [grey] (range 0 .. 255)
    p2_edge: 16
    # best cost must beat every non-neighbouring cost by this margin [%] (range 0 .. 100)
    uniqueness_ratio: 5
    # left-right check tolerance; < 0 disables [px] (range -1 .. 64)
    lr_max_diff: 1
    # parabola through the aggregated costs around the winner
    subpixel: true
    # disparity blobs smaller than this are removed; 0 disables [px] (range 0 .. 100000)
    speckle_size: 100
    # disparity step that still joins a speckle blob [px] (range 0 .. 64)
    speckle_range: 2
    # fill holes: background of the row, then an image-guided weighted median
    fill_holes: true
    # radius of that weighted median; 0 = none [px] (range 0 .. 50)
    fill_median_radius: 0
    # colour sensitivity of that median (range 0.1 .. 1000)
    fill_median_sigma: 25.5
    # 1 = match at full resolution, 2 = at half resolution (range 1 .. 2)
    downscale: 2
  # Disparity post-processing beyond the seed (figures in docs/stereo.md).
  post:
    # match right-to-left too and drop pixels whose disparities disagree
    lr_check: false
    # largest left-right disagreement accepted [px] (range 0 .. 64)
    lr_max_diff: 1
    # edge-aware WLS filter guided by the left image (fills holes)
    wls: false
    # WLS smoothness (range 0 .. 1000000)
    wls_lambda: 8000
    # WLS colour sensitivity (range 0.1 .. 10)
    wls_sigma: 1.5
    # with wls: pixels of lower left-right confidence become invalid (range 0 .. 1)
    min_confidence: 0
    # re-fit sub-pixel disparities on the ZNCC cost
    subpixel: false
  # Matching restricted to a rectangle of the rectified left image.
  roi:
    # match only inside the rectangle
    enabled: false
    # left column [px] (range 0 .. 100000)
    x: 0
    # top row [px] (range 0 .. 100000)
    y: 0
    # 0 = to the right border [px] (range 0 .. 100000)
    width: 0
    # 0 = to the bottom border [px] (range 0 .. 100000)
    height: 0
    # use the world crop box projected into the image instead
    from_crop_box: false
    # added around the projected crop box [px] (range 0 .. 1000)
    margin: 8
  # Disparity -> organized cloud through Q.
  reproject:
    # nearer points become NaN [m] (range 0 .. 10000)
    min_depth: 0
    # farther points become NaN [m] (range 0 .. 10000)
    max_depth: 100
    # colour the points from the rectified left image
    colour: true
  # Depth image (+ intensity or colour) -> organized cloud.
  depth:
    # metres per count of a 16UC1 depth image [m] (range 1e-06 .. 1)
    depth_unit_16u: 0.001
    # nearer depths are invalid [m] (range 0 .. 10000)
    min_depth: 0
    # farther depths are invalid [m] (range 0 .. 10000)
    max_depth: 100
    # the depth image is raw: undistort it first (else it is rectified)
    undistort: false
  # World frame of the crop box: from an ArUco marker or a fixed extrinsic.
  world:
    # none (camera frame) | marker | fixed
    source: none
    # fixed: pose of the (left rectified) camera in the world, [tx, ty, tz, qx, qy, qz, qw]
    T_world_camera: [0, 0, 0, 0, 0, 0, 1]
    # marker: pose of the marker in the world, [tx, ty, tz, qx, qy, qz, qw]
    T_world_marker: [0, 0, 0, 0, 0, 0, 1]
    # cv::aruco predefined dictionary, e.g. DICT_4X4_50, DICT_6X6_250, DICT_ARUCO_ORIGINAL
    marker_dictionary: DICT_4X4_50
    # id of the marker that defines the world (range 0 .. 100000)
    marker_id: 0
    # printed side of the marker's black square [m] (range 0.001 .. 10)
    marker_side_length: 0.1
    # sub-pixel corner refinement
    marker_refine_corners: true
    # marker: a frame without the marker is an error
    required: true
# Underwater images (seed 000): enhancement, ROI_area, ROI_colour, ROI_shape, mono cylinder pose (objrec_underwater).
underwater:
  # Seed 000 section 3.1: colour restoration, contrast mask on CIELAB L, CLAHE.
  enhance:
    # colour restoration first: none | gray_world | red_compensation
    colour: red_compensation
    # red_compensation strength (range 0 .. 5)
    red_alpha: 1
    # L_out = gain L_in - (gain - 1) median(L_in) on CIELAB L
    contrast_mask: true
    # the contrast mask's gain (seed 1.5) (range 1 .. 4)
    contrast_gain: 1.5
    # the contrast mask's median aperture, odd [px] (range 3 .. 255)
    median_size: 15
    # CLAHE on CIELAB L after the contrast mask
    clahe: true
    # CLAHE clip limit (range 0.1 .. 40)
    clahe_clip: 2
    # CLAHE tiles per side (range 1 .. 64)
    clahe_tiles: 8
  # ROI_area: hue levels whose convex hull covers less than max_area of the image.
  area:
    # hue quantisation levels (seed 16) (range 2 .. 180)
    hue_levels: 16
    # a level covering this share of the image or more is background (seed 0.5) (range 0 .. 1)
    max_area: 0.5
    # less saturated pixels have no hue and join no level (range 0 .. 1)
    min_saturation: 0.1
    # opening of each level before its hull; 0 = off [px] (range 0 .. 255)
    open_size: 3
    # a level with fewer pixels than this share of the image is noise (range 0 .. 1)
    min_pixels: 0.001
  # ROI_colour: weighted HSV distance to a target colour below a threshold.
  colour:
    # target hue [deg] (range 0 .. 360)
    hue: 25
    # target saturation (range 0 .. 1)
    saturation: 0.6
    # target value (range 0 .. 1)
    value: 0.6
    # weight of the hue difference (1 = half a turn) (range 0 .. 10)
    hue_weight: 1
    # weight of the saturation difference (range 0 .. 10)
    sat_weight: 1
    # weight of the value difference (range 0 .. 10)
    value_weight: 0.5
    # pixels nearer than this are the target (range 0 .. 3)
    threshold: 0.3
  # ROI_shape (seed 3.2): k-means on [h, s, v, |Sobel|], closing, components, contour segments, eq. 1-3.
  shape:
    # downscale to this width first; 0 = full size [px] (range 0 .. 100000)
    working_width: 320
    # k of k-means (seed 3) (range 2 .. 16)
    clusters: 4
    # k-means iteration cap (range 1 .. 1000)
    kmeans_iterations: 20
    # feature weight of hue (range 0 .. 10)
    weight_hue: 1
    # feature weight of saturation (range 0 .. 10)
    weight_saturation: 1
    # feature weight of value (range 0 .. 10)
    weight_value: 1
    # feature weight of the Sobel magnitude (range 0 .. 10)
    weight_gradient: 1
    # dilation then erosion kernel, odd; 0 = off [px] (range 0 .. 255)
    close_size: 5
    # smaller components (share of the image) are dropped (range 0 .. 1)
    min_area: 0.005
    # larger components (share of the image) are background (range 0 .. 1)
    max_area: 0.2
    # Douglas-Peucker tolerance of the straight segments [px] (range 0.1 .. 100)
    segment_tolerance: 2
    # shorter segments do not count towards min_segments [px] (range 0 .. 10000)
    min_segment_length: 8
    # a contour needs this many counted segments (range 0 .. 1000)
    min_segments: 2
    # n_h of eq. 1 over a quarter turn (range 2 .. 3600)
    histogram_bins: 90
    # eq. 3: valid when mean(h) < sigma_th max(h) (range 0 .. 1)
    sigma_th: 0.03
    # contour points this close to the border are the border [px] (range 0 .. 100)
    border_margin: 2
    # drop regions that touch the image border (not in the seed)
    reject_border: false
    # drop axis-aligned box-filling regions: text overlays, bars (not in the seed)
    reject_overlay: true
    # region / bounding box area at which an axis-aligned region is an overlay (range 0 .. 1)
    overlay_fill: 0.85
    # how close to the image axes counts as axis-aligned [deg] (range 0 .. 45)
    overlay_angle: 3
    # drop regions made mostly of white strokes: burnt-in text, logos (not in the seed)
    reject_text: true
    # with reject_text: a pixel whose three channels all reach this is white (range 0 .. 1)
    text_value: 0.8
    # with reject_text: a region with this share of white pixels is text (range 0 .. 1)
    text_share: 0.25
    # of two validated regions overlapping more (box IoU), the smaller is dropped (range 0 .. 1)
    suppress_overlap: 0.5
    # largest (seed) | best (highest score) | all validated regions
    select: largest
    # a region this much inside the exclusion mask is dropped (range 0 .. 1)
    exclusion_overlap: 0.5
  # Mono pose of a cylinder of known radius (seed eq. 4-5).
  cylinder:
    # the cylinder's radius [m] (range 0.0001 .. 100)
    radius: 0.05
    # tangent planes closer than this give no distance [deg] (range 0 .. 90)
    min_angle_deg: 0.05
  # Stereo cylinder fits (seed 3.4): RANSAC, PSO, DE with the distance of eq. 6-8, then least squares.
  cylinder_fit:
    # w of eq. 8: w d_E [m] + (1 - w) d_N [rad]; 1 = no normals (range 0 .. 1)
    weight: 0.9
    # inlier threshold on eq. 8 (range 1e-06 .. 10)
    threshold: 0.01
    # PCA normal neighbourhood when the cloud has none [m] (range 0.0001 .. 10)
    normal_radius: 0.015
    # smallest radius searched [m] (range 0 .. 100)
    radius_min: 0.01
    # largest radius searched [m] (range 0.0001 .. 100)
    radius_max: 0.2
    # known radius: search window +- this, and the check [m] (range 0 .. 100)
    radius_tolerance: 0.005
    # candidates are scored on this many points (seeded draw); 0 = all (range 0 .. 1e+08)
    score_points: 2000
    # fewer finite points is an error (range 3 .. 1e+08)
    min_points: 20
    # least-squares rounds on the inliers; 0 = none (range 0 .. 100)
    refine_rounds: 2
    # Levenberg-Marquardt iterations per round (range 1 .. 1000)
    refine_iterations: 10
    # random seed (range 0 .. 1e+09)
    seed: 1
    # PSO / DE start from cylinders of random oriented point pairs, not uniform draws
    sample_init: true
    # RANSAC on pairs of oriented points.
    ransac:
      # hypotheses at most (range 1 .. 1000000)
      max_iterations: 1000
      # hypotheses at least (range 1 .. 1000000)
      min_iterations: 50
      # stop once an all-inlier sample was drawn with this probability (range 0 .. 1)
      confidence: 0.999
    # Particle swarm over axis point, axis angles and radius.
    pso:
      # swarm size (range 2 .. 10000)
      particles: 20
      # swarm updates (range 1 .. 100000)
      iterations: 50
      # velocity kept per update (range 0 .. 2)
      inertia: 0.7298
      # pull towards a particle's own best (range 0 .. 5)
      cognitive: 1.49618
      # pull towards the swarm's best (range 0 .. 5)
      social: 1.49618
    # Differential evolution DE/rand/1/bin over the same parameters.
    de:
      # members (range 4 .. 10000)
      population: 20
      # generations (range 1 .. 100000)
      generations: 50
      # F: scale of the difference vector (range 0 .. 2)
      differential: 0.6
      # CR: share of coordinates from the mutant (range 0 .. 1)
      crossover: 0.9
  # A cylinder from a rectified pair and a mask: matching, the masked cloud, a cylinder_fit method, photometric refinement.
  stereo_cylinder:
    # service/stereo's matcher: bm | sgbm | accurate (census + SGM)
    matcher: bm
    # bm / sgbm matching window, odd [px] (range 1 .. 255)
    window: 9
    # disparities searched, a multiple of 16 [px] (range 16 .. 2048)
    disparity_range: 192
    # the matched rectangle is the mask's box grown by this [px] (range 0 .. 1000)
    roi_margin: 8
    # the mask is eroded by this before its points are fitted [px] (range 0 .. 100)
    erode_px: 2
    # eq. 8 inlier threshold of this stage's fits; 0 = cylinder_fit.threshold (range 0 .. 10)
    fit_threshold: 0.02
    # PCA normal neighbourhood of this stage's cloud; 0 = cylinder_fit.normal_radius [m] (range 0 .. 10)
    fit_normal_radius: 0.03
    # photometric refinement of the fitted cylinder against the two images (not in the seed)
    refine: true
    # Gaussian blur before the band-pass; a first pass runs at twice this [px] (range 0.1 .. 20)
    refine_sigma_px: 1
    # band-pass: blurred image minus its box mean over this square, odd [px] (range 3 .. 255)
    refine_highpass_px: 9
    # mask pixels used at most (regular subsample) (range 100 .. 1e+07)
    refine_max_pixels: 6000
    # Levenberg-Marquardt iterations per pass (two passes per start) (range 1 .. 100000)
    refine_iterations: 50
    # a refinement moving the radius or axis more than this is rejected [m] (range 0.0001 .. 10)
    refine_max_change: 0.1
    # weight of a mask boundary pixel's silhouette residual (ray to surface [px]) against a masked pixel's photometric one; 0 = none (range 0 .. 1000)
    refine_silhouette_weight: 1
    # scale of the silhouette residuals (Cauchy) [px] (range 0.01 .. 100)
    refine_silhouette_px: 3
    # a second start: radius + this, axis as far away (front kept); 0 = one start [m] (range 0 .. 1)
    refine_start_offset: 0.01
    # a masked pixel whose ray misses the cylinder costs as a difference of this many scales (range 0 .. 100)
    refine_miss_cost: 3
  # optional mask image (255 = the vehicle's own arm) ROI_shape ignores; empty = none
  exclusion_mask: ""
  # objrec-service: stereo pairs (STEREO requests, the ROS 2 stereo topics) also get their left image's 2-D detections (objrec/image_result/<client>, /objrec/detections_2d); costs enhancement + ROI_shape per pair
  stereo_left_detections: false
# DDS settings of every objrec program (objrec_dds).
dds:
  # DDS Security identity folder made by scripts/make-security.sh (DIR/service, DIR/recognizer, DIR/enroller); relative to this file's folder; "" = off
  security: ""
  # Several objrec-service instances on one domain (docs/service.md, README "Several instances").
  fleet:
    # an instance whose last status is older than this is taken for gone (service and client); 2-3 status periods [ms] (range 100 .. 600000)
    member_timeout_ms: 3000
    # a service publishes its status at least this often, so that the others notice its death within takeover_ms [ms] (range 20 .. 60000)
    heartbeat_ms: 200
    # service: an instance silent this long no longer serves the unaddressed path and the ROS 2 topics, another takes them; >= 3 heartbeats, the same heartbeat_ms on every instance [ms] (range 60 .. 600000)
    takeover_ms: 700
    # a starting service listens this long for the others before it serves the unaddressed request path (the smallest live id serves it) [ms] (range 0 .. 600000)
    join_wait_ms: 1500
    # request ids a service remembers: a request it has seen already is answered once (range 1 .. 1e+07)
    dedup_window: 4096
    # client: a request unanswered this long is sent to another instance as well (same id, first answer wins); 0 = only when its instance is gone [ms] (range 0 .. 3600000)
    resend_after_ms: 0
    # client: instances one request is sent to at most (range 1 .. 100)
    max_attempts: 3
    # service: the part K/N of a database split by objrec-enroll split that this instance serves (--shard); "" = the whole database
    shard: ""
