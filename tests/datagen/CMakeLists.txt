# objrec_datagen: the test-data and demo-data generator (procedural and real meshes -> z-buffer rendering ->
# stereo/turbid noise -> dataset folders in docs/dataset-format.md). No PCL headers: files are written by a small
# local PCD writer and read back in the tests with objrec_core's loadCloud.
add_library(objrec_datagen
  src/mesh.cpp
  src/mesh_io.cpp
  src/shapes.cpp
  src/render.cpp
  src/noise.cpp
  src/views.cpp
  src/pcd_writer.cpp
  src/dataset.cpp
  src/presets.cpp
  src/underwater.cpp
)
target_include_directories(objrec_datagen PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(objrec_datagen PUBLIC objrec_core Eigen3::Eigen PRIVATE TBB::tbb nlohmann_json::nlohmann_json)
# The underwater image sets (underwater.hpp) are written as PNG with OpenCV; no OpenCV type in the headers.
target_link_libraries(objrec_datagen PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)

add_executable(objrec-datagen tools/objrec_datagen_main.cpp)
target_link_libraries(objrec-datagen PRIVATE objrec_datagen CLI11::CLI11)

# A contact sheet of rendered objects, for looking at the catalogue or at meshes by eye.
add_executable(objrec-datagen-preview tools/objrec_datagen_preview.cpp)
target_link_libraries(objrec-datagen-preview PRIVATE objrec_datagen CLI11::CLI11 opencv_core opencv_imgproc opencv_imgcodecs)

# Tests: all datagen tests together take a few seconds (they render small datasets).
objrec_add_test(datagen_geometry_test
  SOURCES test/test_mesh_io.cpp test/test_shapes.cpp test/test_render.cpp test/test_noise.cpp
  LIBS objrec_datagen)
objrec_add_test(datagen_dataset_test SOURCES test/test_dataset.cpp LIBS objrec_datagen nlohmann_json::nlohmann_json TBB::tbb)
objrec_add_test(datagen_cli_test SOURCES test/test_cli.cpp LIBS objrec_datagen)
target_compile_definitions(datagen_cli_test PRIVATE OBJREC_DATAGEN_EXE="$<TARGET_FILE:objrec-datagen>")
add_dependencies(datagen_cli_test objrec-datagen)

# Leave-one-scan-out dataset folders from real range scans (the Stanford .conf format), for held-out reporting.
add_executable(objrec-realscans tools/objrec_realscans_main.cpp)
target_link_libraries(objrec-realscans PRIVATE objrec_datagen CLI11::CLI11 nlohmann_json::nlohmann_json)
