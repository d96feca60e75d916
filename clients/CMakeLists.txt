# clients/: what talks to the recogniser from outside -- the result JSON shared by every tool (and by the
# service's logging), and the command-line tools. Nothing here links the middleware yet; when the DDS client
# library arrives it gets its own target next to these, so that the offline paths keep building without it.

# objrec_result_json: RecognitionOutput -> JSON, one format for objrec-recognize, objrec-eval and the service log.
add_library(objrec_result_json src/result_json.cpp)
target_include_directories(objrec_result_json PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(objrec_result_json PUBLIC objrec_core nlohmann_json::nlohmann_json)

# objrec_cli_common: what every CLI shares (config loading, logging setup, number-list parsing, error -> exit code).
# Private to the tools: its header lives in src/.
add_library(objrec_cli_common STATIC src/cli_common.cpp)
target_include_directories(objrec_cli_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(objrec_cli_common PUBLIC objrec_core CLI11::CLI11 PRIVATE spdlog::spdlog)

# objrec-enroll: the model database's operator tool (add, import, list, show, remove, export, reindex, check).
add_executable(objrec-enroll src/enroll_main.cpp)
target_link_libraries(objrec-enroll PRIVATE objrec_model_db objrec_cli_common nlohmann_json::nlohmann_json spdlog::spdlog SQLite::SQLite3)

# objrec-recognize: offline recognition of cloud files with the same library call the service makes.
add_executable(objrec-recognize src/recognize_main.cpp)
target_link_libraries(objrec-recognize PRIVATE objrec_model_db objrec_result_json objrec_cli_common spdlog::spdlog)
# --image alone: the underwater 2-D detectors and mono primitive poses (issue 11).
target_link_libraries(objrec-recognize PRIVATE objrec_underwater opencv_imgcodecs)

# objrec_eval and objrec-eval (someone else's directory; present once it is committed).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/eval/CMakeLists.txt)
  add_subdirectory(src/eval)
endif()

# objrec_client (DDS) and the tools that talk to a running objrec-service.
add_subdirectory(dds)
