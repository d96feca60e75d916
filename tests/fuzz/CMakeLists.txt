# Fuzz harnesses, one per input surface (README "Reliability"). Each harness-<name>.cpp defines
# LLVMFuzzerTestOneInput and is built twice:
#   normal build (GCC):      objrec-fuzz-replay-<name>, the harness + replay_main.cpp, run by ctest over
#                            corpus/<name>/ (the seeds and every crasher found), so each finding stays a test;
#   OBJREC_FUZZ=ON (clang):  objrec-fuzz-<name>, the harness + libFuzzer, with ASan/UBSan (scripts/fuzz.sh).
# corpus/<name>/ holds seeds written by the project's own writers (objrec-fuzz-seeds) and the crashers.
add_library(objrec_fuzz_support STATIC fuzz_support.cpp)
target_include_directories(objrec_fuzz_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(objrec_fuzz_support PUBLIC objrec_core)

set(OBJREC_FUZZ_HARNESSES "")
# objrec_add_fuzzer(NAME LIBS...)
function(objrec_add_fuzzer name)
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/harness_${name}.cpp)
  add_executable(objrec-fuzz-replay-${name} ${src} replay_main.cpp)
  target_link_libraries(objrec-fuzz-replay-${name} PRIVATE objrec_fuzz_support ${ARGN})
  if(OBJREC_BUILD_TESTS)
    add_test(NAME fuzz_replay.${name}
             COMMAND objrec-fuzz-replay-${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  endif()
  if(OBJREC_FUZZ)
    add_executable(objrec-fuzz-${name} ${src})
    target_link_libraries(objrec-fuzz-${name} PRIVATE objrec_fuzz_support ${ARGN})
    target_link_options(objrec-fuzz-${name} PRIVATE -fsanitize=fuzzer)
  endif()
  set(OBJREC_FUZZ_HARNESSES ${OBJREC_FUZZ_HARNESSES} ${name} PARENT_SCOPE)
endfunction()

objrec_add_fuzzer(cloud_pcd)                                  # loadCloud on .pcd files
objrec_add_fuzzer(cloud_ply)                                  # loadCloud on .ply files
objrec_add_fuzzer(ros2_msgs objrec_dds objrec_dds_images)     # PointCloud2 / Image / CameraInfo off the wire
objrec_add_fuzzer(dds_request objrec_service_input)           # RecognitionRequest as the service decodes it
objrec_add_fuzzer(dds_enrolment objrec_service_input)         # EnrolmentRequest as the service decodes it
objrec_add_fuzzer(config_yaml objrec_stereo)                  # objrec.yaml (recognition + stereo sections)
objrec_add_fuzzer(camera_info_yaml objrec_stereo)             # camera_info YAML
objrec_add_fuzzer(middlebury_calib objrec_stereo)             # Middlebury calib.txt
objrec_add_fuzzer(recording objrec_recording)                 # objrec-record's recording files
objrec_add_fuzzer(queries_csv nlohmann_json::nlohmann_json)  # a dataset's queries.csv
# The CSV reader alone (clients/src/eval/dataset.cpp), not the whole evaluation engine with its OpenCV plots:
# the sanitised fuzz build is slow to compile.
foreach(t objrec-fuzz-replay-queries_csv objrec-fuzz-queries_csv)
  if(TARGET ${t})
    target_sources(${t} PRIVATE ${PROJECT_SOURCE_DIR}/clients/src/eval/dataset.cpp)
    target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/clients/include)
  endif()
endforeach()

# The list scripts/fuzz.sh runs (one name a line).
string(REPLACE ";" "\n" _list "${OBJREC_FUZZ_HARNESSES}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/harnesses.txt "${_list}\n")

# objrec-fuzz-seeds OUT: writes the seed corpus with the project's own writers (see corpus/README.md).
add_executable(objrec-fuzz-seeds make_seeds.cpp)
target_link_libraries(objrec-fuzz-seeds PRIVATE objrec_fuzz_support objrec_dds objrec_dds_images objrec_recording
                      objrec_stereo)
