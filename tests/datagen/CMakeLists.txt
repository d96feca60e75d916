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
)
target_include_directories(objrec_datagen PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(objrec_datagen PUBLIC objrec_core Eigen3::Eigen PRIVATE TBB::tbb nlohmann_json::nlohmann_json)

add_executable(objrec-datagen tools/objrec_datagen_main.cpp)
target_link_libraries(objrec-datagen PRIVATE objrec_datagen CLI11::CLI11)
