# clients/dds: the DDS client library and the tools that talk to a running objrec-service.
#
# objrec_client: objrec::Client (include/objrec/client.hpp). Links Cyclone through objrec_dds; its public
# header has no DDS types.
add_library(objrec_client STATIC src/client.cpp)
target_include_directories(objrec_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(objrec_client PUBLIC objrec_core PRIVATE objrec_dds spdlog::spdlog Threads::Threads)

# The DDS modes of objrec-recognize (no --db) and objrec-enroll (--service) sit beside their offline paths.
target_link_libraries(objrec-recognize PRIVATE objrec_client)
target_link_libraries(objrec-enroll PRIVATE objrec_client)
