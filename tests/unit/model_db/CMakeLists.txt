# Tests of objrec_model_db, on real SQLite files in temp directories. Suite names start with model_db, so
# `ctest --test-dir build-db -R model_db` runs them all.

# A second process for the tests (enrols, holds locks, opens files unprivileged); see its header comment.
add_executable(model_db_test_helper model_db_test_helper.cpp)
target_link_libraries(model_db_test_helper PRIVATE objrec_model_db SQLite::SQLite3)

objrec_add_test(model_db_store_test SOURCES model_db_store_test.cpp LIBS objrec_model_db SQLite::SQLite3)
objrec_add_test(model_db_errors_test SOURCES model_db_errors_test.cpp LIBS objrec_model_db SQLite::SQLite3)
objrec_add_test(model_db_primitive_test SOURCES model_db_primitive_test.cpp LIBS objrec_model_db SQLite::SQLite3)
target_compile_definitions(model_db_primitive_test PRIVATE OBJREC_MODEL_DB_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
objrec_add_test(model_db_process_test SOURCES model_db_process_test.cpp LIBS objrec_model_db SQLite::SQLite3)
target_compile_definitions(model_db_process_test PRIVATE
  OBJREC_MODEL_DB_HELPER="$<TARGET_FILE:model_db_test_helper>")
add_dependencies(model_db_process_test model_db_test_helper)

if(OBJREC_BUILD_BENCHMARKS)
  # Load-time benchmark; see the command and the figures in model_db_bench_load.cpp's header.
  add_executable(model_db_bench_load model_db_bench_load.cpp)
  target_link_libraries(model_db_bench_load PRIVATE objrec_model_db SQLite::SQLite3)
endif()
