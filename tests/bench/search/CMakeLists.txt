# objrec-bench-search (opt-in, never run by ctest): FLANN's randomised k-d forest against nanoflann's exact k-d
# tree for each descriptor search of the pipeline, same run. Command and figures: README (Recognition).
add_executable(objrec-bench-search search_bench.cpp)
target_link_libraries(objrec-bench-search PRIVATE objrec_core objrec_model_db CLI11::CLI11)
