# Unit tests of objrec_eval (clients/src/eval): tiny hand-checkable cases for every metric.
objrec_add_test(test_eval
  SOURCES
    test_geometry.cpp
  LIBS objrec_eval)
