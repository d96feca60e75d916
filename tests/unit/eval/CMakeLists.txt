# Unit tests of objrec_eval (clients/src/eval): tiny hand-checkable cases for every metric.
objrec_add_test(test_eval
  SOURCES
    test_dataset.cpp
    test_geometry.cpp
    test_metrics.cpp
    test_occlusion.cpp
    test_report.cpp
    test_evaluate.cpp
  LIBS objrec_eval ${OpenCV_LIBS})
target_include_directories(test_eval SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
