# clients/dds: the DDS client library and the tools that talk to a running objrec-service.
#
# objrec_client: objrec::Client (include/objrec/client.hpp). Links Cyclone through objrec_dds; its public
# header has no DDS types.
add_library(objrec_client STATIC src/client.cpp src/shard_merge.cpp src/remote_catalogue.cpp)
target_include_directories(objrec_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# RemoteCatalogue implements objrec_model_db's Catalogue interface (objrec/catalogue.hpp).
target_link_libraries(objrec_client PUBLIC objrec_core objrec_model_db objrec_stereo objrec_underwater PRIVATE objrec_dds objrec_dds_images spdlog::spdlog Threads::Threads)
# ServiceStatusInfo is objrec_dds's plain ServiceStatus (service_status.hpp, no DDS types): its headers only.
target_include_directories(objrec_client PUBLIC $<TARGET_PROPERTY:objrec_dds,INTERFACE_INCLUDE_DIRECTORIES>)

# The DDS modes of objrec-recognize (no --db) and objrec-enroll (--service) sit beside their offline paths.
target_link_libraries(objrec-recognize PRIVATE objrec_client objrec_dds)
target_link_libraries(objrec-enroll PRIVATE objrec_client objrec_dds)

# objrec_recording: the recording file format (include/objrec/recording.hpp); no DDS inside.
add_library(objrec_recording STATIC src/recording.cpp)
target_include_directories(objrec_recording PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(objrec_recording PUBLIC objrec_core)

# objrec-record / objrec-replay: record the clouds on a topic; replay them to the service and compare answers.
add_executable(objrec-record tools/record_main.cpp)
target_link_libraries(objrec-record PRIVATE objrec_dds objrec_recording objrec_cli_common spdlog::spdlog Threads::Threads)
add_executable(objrec-replay tools/replay_main.cpp)
target_link_libraries(objrec-replay PRIVATE objrec_client objrec_dds objrec_recording objrec_model_db objrec_cli_common
  nlohmann_json::nlohmann_json spdlog::spdlog)
