# service/dds: the DDS side of objrec. objrec_core (service/src) never links Cyclone; these targets do.
#
# objrec_dds: the RAII layer over the Cyclone C API, objrec's Cyclone configuration, the topic names and QoS, and
# every conversion between objrec's types and the wire types. Shared by objrec-service and the client library.
add_library(objrec_dds STATIC
  src/dds.cpp
  src/settings.cpp
  src/dds_config.cpp
  src/topics.cpp
  src/convert.cpp
  src/fleet.cpp
  src/xcdr1_guard.cpp)
target_include_directories(objrec_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(objrec_dds PUBLIC objrec_idl objrec_core PRIVATE spdlog::spdlog yaml-cpp)
# DDS Security: Debian keeps Cyclone's plugins in libddsc0debian/, off the loader's path; record where they are.
if(TARGET CycloneDDS::dds_security_auth)
  target_compile_definitions(objrec_dds PRIVATE
    OBJREC_DDS_SECURITY_PLUGIN_DIR="$<TARGET_FILE_DIR:CycloneDDS::dds_security_auth>")
endif()

# objrec_dds_images: sensor_msgs Image / CameraInfo <-> objrec_stereo, for stereo and depth requests. Apart from
# objrec_dds so that the cloud path needs no OpenCV.
add_library(objrec_dds_images STATIC src/image_convert.cpp)
target_link_libraries(objrec_dds_images PUBLIC objrec_dds objrec_stereo objrec_underwater)

# objrec-service: the recognition service (the one DDS adapter of the recogniser).
# objrec_service_input: how the service decodes what arrives (image requests -> cloud, a colour image and its
# camera_info -> what the detector takes, enrolment requests -> changes). A library of its own so that the fuzz harnesses (tests/fuzz) run the service's own decoding.
add_library(objrec_service_input STATIC
  server/image_input.cpp
  server/image_request.cpp
  server/enrolment_request.cpp)
target_include_directories(objrec_service_input PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/server)
# model_store.hpp's types (EnrolmentChange) come from objrec_model_db's headers; no model_db code runs here, so
# only its headers are needed (and the fuzz build does not compile the database).
target_include_directories(objrec_service_input PUBLIC $<TARGET_PROPERTY:objrec_model_db,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(objrec_service_input PUBLIC objrec_dds objrec_dds_images)

# server.cpp is the wiring (start, the dispatcher loop, the threads, shutdown); each role has its own file pair
# (server.cpp's head lists them).
add_executable(objrec-service
  server/main.cpp
  server/server.cpp
  server/recognition_handler.cpp
  server/ros_bridge.cpp
  server/enrolment_handler.cpp
  server/catalogue_publisher.cpp
  server/status_publisher.cpp
  server/wire_failure.cpp
  server/membership.cpp
  server/request_intake.cpp
  server/model_store.cpp)
target_link_libraries(objrec-service PRIVATE objrec_service_input objrec_dds objrec_dds_images objrec_model_db CLI11::CLI11 spdlog::spdlog Threads::Threads)
