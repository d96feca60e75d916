# objrec_core: the recognition library. It never links the middleware; only objrec-service (the DDS adapter)
# and the client library do.
add_library(objrec_core
  src/cloud.cpp
  src/cloud_io.cpp
  src/error.cpp
  src/pose.cpp
  src/config.cpp
  src/search.cpp
  src/features.cpp
  src/model.cpp
  src/preprocess.cpp
  src/registration.cpp
  src/verification.cpp
  src/acceptance.cpp
  src/cylinder_fit.cpp    # seed 000 3.4: the stereo cylinder fits (Eigen only), shared with objrec_underwater
  src/cylinder_synth.cpp
  src/primitives.cpp      # enrolled primitives tested against each cluster (issue 11 section 2)
  src/recognizer.cpp
  src/stages/describe.cpp
  src/stages/shortlist.cpp
  src/stages/align.cpp
  src/stages/select.cpp
  src/stages/refine.cpp
  src/stages/resolve.cpp
  src/stages/decide.cpp
  src/view_builder.cpp
)
target_include_directories(objrec_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(objrec_core
  PUBLIC Eigen3::Eigen
  PRIVATE ${PCL_LIBRARIES} TBB::tbb yaml-cpp spdlog::spdlog)
target_include_directories(objrec_core SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(objrec_core PRIVATE ${PCL_DEFINITIONS})
add_subdirectory(stereo)
add_subdirectory(underwater)

# objrec_dds and objrec-service: the DDS adapter (links Cyclone; objrec_core does not).
add_subdirectory(dds)
