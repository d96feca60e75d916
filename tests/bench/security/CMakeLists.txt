# objrec-bench-security (opt-in, never run by ctest): a recognition round trip over plain and secured DDS in the
# same run. Command and figures: README (Reliability) and docs/service.md.
add_executable(objrec-bench-security security_bench.cpp)
target_link_libraries(objrec-bench-security PRIVATE objrec_client objrec_model_db objrec_datagen CLI11::CLI11)
target_compile_definitions(objrec-bench-security PRIVATE OBJREC_SERVICE_EXE="$<TARGET_FILE:objrec-service>"
  OBJREC_MAKE_SECURITY="${PROJECT_SOURCE_DIR}/scripts/make-security.sh")
add_dependencies(objrec-bench-security objrec-service)
