# Unit tests of objrec_eval (clients/src/eval): tiny hand-checkable cases for every metric.
# Every test is a process of its own (gtest_discover_tests), so start-up time counts: this binary does not draw,
# and --as-needed keeps OpenCV (a fifth of a second to load its codecs) out of it.
objrec_add_test(test_eval
  SOURCES
    test_dataset.cpp
    test_geometry.cpp
    test_metrics.cpp
    test_occlusion.cpp
    test_report.cpp
    test_evaluate.cpp
  LIBS objrec_eval)
target_link_options(test_eval PRIVATE -Wl,--as-needed)

# The plots and writeOutputs (OpenCV).
objrec_add_test(test_eval_plots SOURCES test_plots.cpp LIBS objrec_eval ${OpenCV_LIBS})
target_include_directories(test_eval_plots SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# The objrec-eval executable on a generated dataset enrolled with objrec-enroll (needs both tools).
if(TARGET objrec-eval AND TARGET objrec-enroll AND TARGET objrec-fit-acceptance AND TARGET objrec-realscans AND TARGET objrec_datagen)
  objrec_add_test(test_eval_cli SOURCES test_cli.cpp LIBS objrec_eval objrec_datagen nlohmann_json::nlohmann_json)
  target_link_options(test_eval_cli PRIVATE -Wl,--as-needed)
  target_compile_definitions(test_eval_cli PRIVATE OBJREC_EVAL_EXE="$<TARGET_FILE:objrec-eval>"
                                                   OBJREC_ENROLL_EXE="$<TARGET_FILE:objrec-enroll>"
                                                   OBJREC_FIT_EXE="$<TARGET_FILE:objrec-fit-acceptance>"
                                                   OBJREC_REALSCANS_EXE="$<TARGET_FILE:objrec-realscans>")
  add_dependencies(test_eval_cli objrec-eval objrec-enroll objrec-fit-acceptance objrec-realscans)
endif()
