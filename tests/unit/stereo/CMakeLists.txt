# Tests of objrec_stereo (issue 4). Real-data tests read ../shared/data and skip with a message where it is absent.

# stereo_add_test(NAME SOURCES... [LIBS ...]): objrec_add_test's executable, with its CTest names prefixed by
# "stereo." so that `ctest -R stereo` selects exactly these tests.
function(stereo_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main Threads::Threads)
  target_compile_definitions(${name} PRIVATE OBJREC_SHARED_DATA="${OBJREC_SHARED_DATA}"
                                              OBJREC_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} TEST_PREFIX "stereo." DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60)
endfunction()

# Rendered images of known geometry (chessboards, markers, textured planes, scenes of objects on a table).
add_library(objrec_stereo_testing STATIC support/synthetic.cpp support/middlebury.cpp support/scene.cpp)
target_include_directories(objrec_stereo_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(objrec_stereo_testing PUBLIC objrec_stereo objrec_datagen opencv_imgproc opencv_calib3d opencv_aruco)

stereo_add_test(stereo_formats_test SOURCES test_formats.cpp LIBS objrec_stereo)
stereo_add_test(stereo_synthetic_test SOURCES test_synthetic.cpp LIBS objrec_stereo_testing)
stereo_add_test(stereo_calibration_test SOURCES test_calibration.cpp LIBS objrec_stereo_testing)
stereo_add_test(stereo_scene_test SOURCES test_scene.cpp LIBS objrec_stereo_testing objrec_datagen)
target_include_directories(stereo_scene_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit/core)
# objrec's census + SGM matcher (accurate / fast): rendered pairs, config, and every Middlebury pair of ../shared/data.
stereo_add_test(stereo_census_sgm_test SOURCES test_census_sgm.cpp LIBS objrec_stereo_testing)
stereo_add_test(stereo_real_data_test SOURCES test_real_data.cpp test_pcl_stereo_pair.cpp LIBS objrec_stereo_testing ${PCL_LIBRARIES})
target_include_directories(stereo_real_data_test SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(stereo_real_data_test PRIVATE ${PCL_DEFINITIONS})

# The command-line tools as processes: exit codes and messages for bad input, outputs for good input.
stereo_add_test(stereo_cli_test SOURCES test_cli.cpp LIBS objrec_stereo_testing)
target_compile_definitions(stereo_cli_test PRIVATE OBJREC_STEREO_EXE="$<TARGET_FILE:objrec-stereo>"
                                                   OBJREC_CALIBRATE_EXE="$<TARGET_FILE:objrec-calibrate>")
add_dependencies(stereo_cli_test objrec-stereo objrec-calibrate)

# objrec-recognize's image inputs as a process, against a real SQLite model database.
stereo_add_test(stereo_recognize_images_test SOURCES test_recognize_images.cpp LIBS objrec_stereo_testing objrec_datagen objrec_model_db)
target_include_directories(stereo_recognize_images_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit/core)
target_compile_definitions(stereo_recognize_images_test PRIVATE OBJREC_RECOGNIZE_EXE="$<TARGET_FILE:objrec-recognize>")
add_dependencies(stereo_recognize_images_test objrec-recognize)

# Stereo and depth requests over real DDS: the real objrec-service on a private loopback domain (60..75).
if(TARGET objrec-service AND TARGET objrec_client)
  stereo_add_test(stereo_dds_test SOURCES ${PROJECT_SOURCE_DIR}/tests/integration/stereo_test.cpp
                  LIBS objrec_stereo_testing objrec_client objrec_dds objrec_model_db objrec_datagen)
  target_include_directories(stereo_dds_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
  target_compile_definitions(stereo_dds_test PRIVATE OBJREC_SERVICE_EXE="$<TARGET_FILE:objrec-service>")
  add_dependencies(stereo_dds_test objrec-service)
endif()

# Benchmarks (opt-in, not run by ctest): docs/stereo.md has the figures and the commands.
if(OBJREC_BUILD_BENCHMARKS)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/bench/stereo ${CMAKE_CURRENT_BINARY_DIR}/bench)
endif()
