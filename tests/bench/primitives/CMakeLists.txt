# objrec-bench-primitives (opt-in, never run by ctest): the latency the enrolled primitives add to recognition,
# against the same database without them, same run, one thread. Command and figures: README (Primitives).
add_executable(objrec-bench-primitives primitives_bench.cpp)
target_link_libraries(objrec-bench-primitives PRIVATE objrec_core objrec_model_db objrec_datagen CLI11::CLI11)
target_include_directories(objrec-bench-primitives PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit/core)  # synthetic.hpp
