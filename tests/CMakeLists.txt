find_package(GTest REQUIRED)
include(GoogleTest)

# objrec_add_test(NAME SOURCES... [LIBS ...]): one GoogleTest executable, its tests registered with CTest.
# Tests that need ../shared/data find it through OBJREC_SHARED_DATA and skip with a message when it is absent.
set(OBJREC_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Recorded data used by tests when present")
function(objrec_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main Threads::Threads)
  target_compile_definitions(${name} PRIVATE OBJREC_SHARED_DATA="${OBJREC_SHARED_DATA}"
                                              OBJREC_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(datagen)
add_subdirectory(scansim)
add_subdirectory(unit/core)
add_subdirectory(unit/model_db)
add_subdirectory(unit/eval)
add_subdirectory(unit/enrolment)
add_subdirectory(unit/stereo)
add_subdirectory(unit/underwater)
add_subdirectory(integration)
if(OBJREC_BUILD_BENCHMARKS)
  add_subdirectory(bench/dds)
  add_subdirectory(bench/security)
  add_subdirectory(bench/search)
endif()
