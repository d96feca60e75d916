# objrec_scansim: a second, independent dataset generator for held-out validation (real meshes -> Embree ray
# casting -> time-of-flight / structured-light / water sensor models -> dataset folders of docs/dataset-format.md).
# From objrec_datagen it takes only the mesh reader and the PCD writer. See README.md.
find_package(embree 3 REQUIRED)

add_library(objrec_scansim
  src/raycaster.cpp
  src/sensor.cpp
  src/poses.cpp
  src/primitives.cpp
  src/dataset.cpp
)
target_include_directories(objrec_scansim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(objrec_scansim
  PUBLIC objrec_datagen objrec_core Eigen3::Eigen
  PRIVATE embree TBB::tbb nlohmann_json::nlohmann_json)

add_executable(objrec-scansim tools/objrec_scansim_main.cpp)
target_link_libraries(objrec-scansim PRIVATE objrec_scansim CLI11::CLI11 TBB::tbb)

# Tests: small meshes written by the tests themselves (no --meshes folder needed); a few seconds in all.
objrec_add_test(scansim_test
  SOURCES test/test_raycaster.cpp test/test_sensor.cpp test/test_dataset.cpp
  LIBS objrec_scansim objrec_eval nlohmann_json::nlohmann_json)
objrec_add_test(scansim_cli_test SOURCES test/test_cli.cpp LIBS objrec_scansim)
target_compile_definitions(scansim_cli_test PRIVATE OBJREC_SCANSIM_EXE="$<TARGET_FILE:objrec-scansim>")
add_dependencies(scansim_cli_test objrec-scansim)
