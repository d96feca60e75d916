# objrec_underwater: seed 000's image pipeline for underwater colour images (enhancement, ROI_area, ROI_colour,
# ROI_shape) and the mono pose of a cylinder of known radius or a box of known sides (issue 11). OpenCV and Eigen only in its headers;
# it links objrec_core for Error and the config visitors, and never the middleware.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)

add_library(objrec_underwater
  src/enhance.cpp
  src/roi.cpp
  src/mono_pose.cpp
  src/box_pose.cpp
  src/dataset.cpp
  src/frame.cpp
  src/image_recognition.cpp
  src/image_eval.cpp
  src/underwater_config.cpp
  src/photometric_cylinder.cpp
)
target_include_directories(objrec_underwater PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(objrec_underwater
  PUBLIC objrec_core Eigen3::Eigen opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_calib3d yaml-cpp)

# objrec_underwater_pcl: PCL's SACMODEL_CYLINDER, the reference of the stereo cylinder fits, behind an Eigen-only
# header; the tool and the tests link it, objrec_underwater does not.
add_library(objrec_underwater_pcl src/pcl_cylinder.cpp)
target_link_libraries(objrec_underwater_pcl PUBLIC objrec_underwater PRIVATE ${PCL_LIBRARIES})
target_include_directories(objrec_underwater_pcl SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(objrec_underwater_pcl PRIVATE ${PCL_DEFINITIONS})

# objrec_underwater_stereo: a cylinder from a rectified pair and a mask (service/stereo's matcher, the fits, PCL's
# reference, the photometric refinement); objrec-underwater and objrec-eval --images (seed Table 4) link it.
add_library(objrec_underwater_stereo src/stereo_cylinder.cpp)
target_link_libraries(objrec_underwater_stereo PUBLIC objrec_underwater PRIVATE objrec_underwater_pcl objrec_stereo opencv_imgproc)

# objrec-underwater: detect in one image, or score a labelled image dataset (TrashCan, SUIM).
add_executable(objrec-underwater tools/underwater_main.cpp)
target_link_libraries(objrec-underwater PRIVATE objrec_underwater objrec_cli_common opencv_imgproc opencv_imgcodecs
                                                nlohmann_json::nlohmann_json spdlog::spdlog)
# --db/--object read a cylinder primitive's radius from the model database (the library itself stays DB-free).
target_link_libraries(objrec-underwater PRIVATE objrec_model_db)
# fit-cylinder / bench-cylinder: PCL's cylinder segmentation as the reference.
target_link_libraries(objrec-underwater PRIVATE objrec_underwater_pcl)
# bench-generated: the stereo matcher of service/stereo on generated pairs.
target_link_libraries(objrec-underwater PRIVATE objrec_stereo objrec_underwater_stereo)
