# Tests of enrolment (objrec_model_db's Enroller) and of the objrec-enroll / objrec-recognize executables, on real
# SQLite files and datasets generated in-process by objrec_datagen. `ctest --test-dir build-enrol -R "^(Enrolment|EnrollCli|RecognizeCli)\\."`.
objrec_add_test(enrolment_test
  SOURCES enrolment_test.cpp
  LIBS objrec_model_db objrec_datagen)

objrec_add_test(enrolment_cli_test
  SOURCES cli_test.cpp
  LIBS objrec_model_db objrec_datagen nlohmann_json::nlohmann_json)
target_compile_definitions(enrolment_cli_test PRIVATE
  OBJREC_ENROLL_EXE="$<TARGET_FILE:objrec-enroll>"
  OBJREC_RECOGNIZE_EXE="$<TARGET_FILE:objrec-recognize>"
  OBJREC_MODEL_DB_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/../model_db/data")
add_dependencies(enrolment_cli_test objrec-enroll objrec-recognize)
