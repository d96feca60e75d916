# objrec-bench-dds (opt-in, never run by ctest): DDS latency vs offline, throughput 1 vs 4 clients, service RSS
# over a soak. Command and figures: docs/service.md.
add_executable(objrec-bench-dds dds_bench.cpp)
target_link_libraries(objrec-bench-dds PRIVATE objrec_client objrec_model_db objrec_datagen CLI11::CLI11 Threads::Threads)
target_compile_definitions(objrec-bench-dds PRIVATE OBJREC_SERVICE_EXE="$<TARGET_FILE:objrec-service>")
add_dependencies(objrec-bench-dds objrec-service)
