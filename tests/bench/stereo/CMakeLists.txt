# Stereo benchmarks: an opt-in executable, never registered with CTest. Figures and commands: docs/stereo.md.
add_executable(objrec-bench-stereo bench_stereo.cpp)
target_link_libraries(objrec-bench-stereo PRIVATE objrec_stereo_testing)
target_compile_definitions(objrec-bench-stereo PRIVATE OBJREC_SHARED_DATA="${OBJREC_SHARED_DATA}")
