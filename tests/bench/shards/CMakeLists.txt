# objrec-bench-shards (opt-in, never run by ctest): N shards of a database against the whole database, same
# queries (issue 15 sections 3 and 6). Command and figures: README "Several instances", docs/deployment.md.
add_executable(objrec-bench-shards shards_bench.cpp)
target_link_libraries(objrec-bench-shards PRIVATE objrec_client CLI11::CLI11 nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(objrec-bench-shards PRIVATE OBJREC_SERVICE_EXE="$<TARGET_FILE:objrec-service>"
                                                       OBJREC_ENROLL_EXE="$<TARGET_FILE:objrec-enroll>")
add_dependencies(objrec-bench-shards objrec-service objrec-enroll)
