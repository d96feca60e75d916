stereo:
  matcher:
    algorithm: bm
    prefilter_size: 9
    prefilter_cap: 31
    correlation_window_size: 15
    min_disparity: 0
    disparity_range: 128
    uniqueness_ratio: 15
    texture_threshold: 9
    speckle_size: 90
    speckle_range: 4
    disp12_max_diff: -1
    sgbm_mode: sgbm
    P1: 200
    P2: 400
  post:
    lr_check: false
    lr_max_diff: 1
    wls: false
    wls_lambda: 8000
    wls_sigma: 1.5
    min_confidence: 0
    subpixel: false
  roi:
    enabled: false
    x: 0
    y: 0
    width: 0
    height: 0
    from_crop_box: false
    margin: 8
  reproject:
    min_depth: 0
    max_depth: 100
    colour: true
  depth:
    depth_unit_16u: 0.001
    min_depth: 0
    max_depth: 100
    undistort: false
  world:
    source: none
    T_world_camera: [0, 0, 0, 0, 0, 0, 1]
    T_world_marker: [0, 0, 0, 0, 0, 0, 1]
    marker_dictionary: DICT_4X4_50
    marker_id: 0
    marker_side_length: 0.1
    marker_refine_corners: true
    required: true
