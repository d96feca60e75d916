# objrec-bench-image-dds (opt-in, never run by ctest): IMAGE requests over DDS against the offline path, on the
# recorded underwater frames. Command and figures: README "Underwater images".
add_executable(objrec-bench-image-dds bench_image_dds.cpp)
target_include_directories(objrec-bench-image-dds PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
target_link_libraries(objrec-bench-image-dds PRIVATE objrec_client objrec_dds objrec_model_db objrec_datagen objrec_underwater
  opencv_imgcodecs GTest::gtest)
target_compile_definitions(objrec-bench-image-dds PRIVATE OBJREC_SERVICE_EXE="$<TARGET_FILE:objrec-service>"
  OBJREC_SHARED_DATA="${OBJREC_SHARED_DATA}")
add_dependencies(objrec-bench-image-dds objrec-service)
