# objrec_stereo: stereo pairs and depth images -> organized clouds in the world frame (issue 4). It links the
# recognition core and OpenCV (with contrib's aruco and ximgproc) and never the middleware: the DDS adapter
# converts sensor_msgs/Image + CameraInfo into the plain structs of image.hpp / camera_info.hpp and calls
# StereoPipeline::process or processDepth.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d aruco ximgproc)

add_library(objrec_stereo
  src/camera_info.cpp
  src/image.cpp
  src/pfm.cpp
  src/stereo_config.cpp
  src/rectify.cpp
  src/matcher.cpp
  src/census_sgm.cpp
  src/reproject.cpp
  src/depth_image.cpp
  src/world_frame.cpp
  src/pipeline.cpp
  src/calibration.cpp
)
target_include_directories(objrec_stereo PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(objrec_stereo
  PUBLIC objrec_core Eigen3::Eigen opencv_core opencv_calib3d
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_aruco opencv_ximgproc yaml-cpp TBB::tbb)

# objrec-stereo: a stereo pair -> disparity PFM (+ organized PCD), for inspection.
add_executable(objrec-stereo tools/stereo_main.cpp)
target_link_libraries(objrec-stereo PRIVATE objrec_stereo objrec_cli_common opencv_imgcodecs spdlog::spdlog)

# objrec-calibrate: chessboard pairs -> left/right camera_info YAML.
add_executable(objrec-calibrate tools/calibrate_main.cpp)
target_link_libraries(objrec-calibrate PRIVATE objrec_stereo objrec_cli_common spdlog::spdlog)
