# Tests of objrec_underwater (issue 11). CTest names start with "underwater." so that `ctest -R underwater`
# selects exactly these. The real-data tests read ../shared/data/underwater and skip with a message where it is
# absent.
function(underwater_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE objrec_underwater opencv_imgproc opencv_imgcodecs ${T_LIBS} GTest::gtest GTest::gtest_main
                                        Threads::Threads)
  target_compile_definitions(${name} PRIVATE OBJREC_SHARED_DATA="${OBJREC_SHARED_DATA}" OBJREC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                              OBJREC_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} TEST_PREFIX "underwater." DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60)
endfunction()

underwater_add_test(underwater_enhance_test SOURCES test_enhance.cpp)
underwater_add_test(underwater_shape_test SOURCES test_shape.cpp)
underwater_add_test(underwater_mono_pose_test SOURCES test_mono_pose.cpp)
underwater_add_test(underwater_real_data_test SOURCES test_real_data.cpp)
underwater_add_test(underwater_cli_test SOURCES test_cli.cpp LIBS objrec_model_db nlohmann_json::nlohmann_json)
add_dependencies(underwater_cli_test objrec-underwater)
underwater_add_test(underwater_box_pose_test SOURCES test_box_pose.cpp)
underwater_add_test(underwater_cylinder_fit_test SOURCES test_cylinder_fit.cpp LIBS objrec_underwater_pcl)
# The ROS 2 messages of an image's answer (/objrec/detections_2d, /objrec/detections), without DDS traffic.
if(TARGET objrec_dds_images)
  underwater_add_test(underwater_ros_messages_test SOURCES test_ros_messages.cpp LIBS objrec_dds_images)
endif()
# objrec-recognize --image and objrec-eval --images as processes (ctest -R 'ImageCli|ImageEval').
underwater_add_test(underwater_image_cli_test SOURCES test_image_cli.cpp LIBS objrec_model_db nlohmann_json::nlohmann_json)
add_dependencies(underwater_image_cli_test objrec-underwater objrec-recognize objrec-eval)
# Generated underwater image sets (tests/datagen's underwater.hpp) against the true poses they were drawn from.
underwater_add_test(underwater_generated_test SOURCES test_generated.cpp LIBS objrec_datagen)
# The stereo cylinder of a generated pair and seed Table 4 in objrec-eval --images (ctest -R StereoCylinder).
underwater_add_test(underwater_stereo_cylinder_test SOURCES test_stereo_cylinder.cpp
                    LIBS objrec_underwater_stereo objrec_stereo objrec_datagen nlohmann_json::nlohmann_json)
add_dependencies(underwater_stereo_cylinder_test objrec-eval)
