# Unit tests of the recognition core (objrec_core). Internal pipeline stages are tested through service/src.
set(CORE_INTERNAL ${PROJECT_SOURCE_DIR}/service/src)

objrec_add_test(core_cloud_io_test SOURCES test_cloud_io.cpp LIBS objrec_core ${PCL_LIBRARIES})
# PCL's own writers make the compressed and ascii files that loadCloud must still read.
target_include_directories(core_cloud_io_test SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(core_cloud_io_test PRIVATE ${PCL_DEFINITIONS})
# Fuzz findings whose GCC replay cannot fail (PCL's 100 TB allocation is a bad_alloc, which loadCloud reports as an
# error) are loaded by the unit test, which asserts the cloud.
target_compile_definitions(core_cloud_io_test PRIVATE OBJREC_FUZZ_CORPUS="${PROJECT_SOURCE_DIR}/tests/fuzz/corpus")
objrec_add_test(core_config_test SOURCES test_config.cpp LIBS objrec_core)

# The FPFH/normal oracle compares against PCL's own classes, so this one test includes PCL headers.
objrec_add_test(core_features_test SOURCES test_features.cpp LIBS objrec_core ${PCL_LIBRARIES})
target_include_directories(core_features_test SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(core_features_test PRIVATE ${PCL_DEFINITIONS})

objrec_add_test(core_registration_test SOURCES test_registration.cpp LIBS objrec_core objrec_datagen)
target_include_directories(core_registration_test PRIVATE ${CORE_INTERNAL})

objrec_add_test(core_recognizer_test SOURCES test_recognizer.cpp LIBS objrec_core objrec_datagen)
objrec_add_test(core_real_data_test SOURCES test_real_data.cpp LIBS objrec_core)
# Enrolled primitives recognised in clouds (issue 11 section 2): real PCL stereo mug, rendered cans and pipes.
objrec_add_test(core_primitive_test SOURCES test_primitives.cpp LIBS objrec_core objrec_datagen objrec_model_db)
target_include_directories(core_primitive_test PRIVATE ${CORE_INTERNAL})
