# Stereo benchmarks: an opt-in executable, never registered with CTest. Figures and commands: docs/stereo.md.
add_executable(objrec-bench-stereo bench_stereo.cpp)
target_link_libraries(objrec-bench-stereo PRIVATE objrec_stereo_testing)
target_compile_definitions(objrec-bench-stereo PRIVATE OBJREC_SHARED_DATA="${OBJREC_SHARED_DATA}")

# objrec-bench-stereo-dds: a stereo pair -> recognition over DDS, end to end (starts the real objrec-service).
if(TARGET objrec-service AND TARGET objrec_client)
  add_executable(objrec-bench-stereo-dds bench_stereo_dds.cpp)
  target_include_directories(objrec-bench-stereo-dds PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
  target_link_libraries(objrec-bench-stereo-dds PRIVATE objrec_stereo_testing objrec_client objrec_dds objrec_model_db
    objrec_datagen GTest::gtest)
  target_compile_definitions(objrec-bench-stereo-dds PRIVATE OBJREC_SERVICE_EXE="$<TARGET_FILE:objrec-service>")
  add_dependencies(objrec-bench-stereo-dds objrec-service)
endif()

# objrec-bench-stereo-recognise: pair -> answer against the same scenes as clean clouds (issue 14), per matcher and
# stereo confidence threshold.
if(TARGET objrec_eval AND TARGET objrec_model_db)
  add_executable(objrec-bench-stereo-recognise bench_stereo_recognise.cpp)
  target_link_libraries(objrec-bench-stereo-recognise PRIVATE objrec_stereo_testing objrec_datagen objrec_eval objrec_model_db objrec_core)
endif()
