cmake_minimum_required(VERSION 3.22)
project(objrec VERSION 0.1.0 LANGUAGES C CXX)

# objrec: 3D object recognition service. See README.md and docs/.
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-Wall -Wextra)

option(OBJREC_BUILD_TESTS "Build unit and integration tests" ON)
option(OBJREC_BUILD_BENCHMARKS "Build the opt-in benchmark targets" ON)
# The fuzz build (scripts/fuzz.sh): clang with libFuzzer, AddressSanitizer and UndefinedBehaviorSanitizer, in its
# own build folder (CC=clang-14 CXX=clang++-14 cmake -B build-fuzz -DOBJREC_FUZZ=ON). Every target is
# instrumented for coverage; only the harnesses link libFuzzer's main. The normal GCC build never needs clang:
# it builds the same harnesses with a corpus-replay main instead (tests/fuzz).
option(OBJREC_FUZZ "Build the libFuzzer harnesses with ASan and UBSan (needs clang)" OFF)
if(OBJREC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "OBJREC_FUZZ needs clang (CC=clang-14 CXX=clang++-14), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  # -fno-sanitize-recover: undefined behaviour stops the run like a crash, so the fuzzer reports it.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

# Every dependency is a Debian 12 package (scripts/setup.sh installs them).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# PCL is only used inside .cpp files of the core; its headers are slow to compile.
find_package(PCL 1.13 REQUIRED COMPONENTS common io kdtree search features filters segmentation sample_consensus)
find_package(TBB REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Threads REQUIRED)
find_package(CycloneDDS 0.10 REQUIRED)  # C API + idlc; only idl/, service/dds and clients/dds use it

add_subdirectory(idl)
add_subdirectory(service)
add_subdirectory(model_db)
add_subdirectory(clients)
if(OBJREC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(OBJREC_BUILD_TESTS OR OBJREC_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
