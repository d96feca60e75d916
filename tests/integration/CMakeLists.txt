# Integration tests over real DDS on loopback: each test starts the real objrec-service (a separate process) on
# a private domain (each executable its own base id, see support/service_fixture.hpp) with a real SQLite
# database enrolled from a generated dataset, and talks to it with the real objrec::Client (or, for the ROS 2
# path, with nothing but the ROS 2 wire types and the Cyclone C API).
#   ctest --test-dir build -R '^(UnderwaterImages|Recognition|BadInput|Load|LiveEnrolment|Ros2Wire|Ros2Images|Lifecycle|DdsCli|SampleLimits|DdsSecurity|DatabaseFaults|ClientFaults|FleetRules|Fleet|ShardRules|Shards)' --output-on-failure
set(OBJREC_IT_LIBS objrec_client objrec_dds objrec_model_db objrec_datagen)

function(objrec_integration_test name)
  objrec_add_test(${name} SOURCES ${ARGN} LIBS ${OBJREC_IT_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    OBJREC_SERVICE_EXE="$<TARGET_FILE:objrec-service>"
    OBJREC_RECOGNIZE_EXE="$<TARGET_FILE:objrec-recognize>"
    OBJREC_ENROLL_EXE="$<TARGET_FILE:objrec-enroll>")
  add_dependencies(${name} objrec-service objrec-recognize objrec-enroll)
endfunction()

objrec_integration_test(integration_recognition_test recognition_test.cpp)
objrec_integration_test(integration_bad_input_test bad_input_test.cpp)
objrec_integration_test(integration_load_test load_test.cpp)
objrec_integration_test(integration_cli_test cli_test.cpp)
target_link_libraries(integration_cli_test PRIVATE nlohmann_json::nlohmann_json)
objrec_integration_test(integration_enrolment_test enrolment_test.cpp)
objrec_integration_test(integration_ros2_wire_test ros2_wire_test.cpp)
# The ros2_msgs fuzz finding over the wire: raw XCDR2 CameraInfo bytes sent to the service running under valgrind.
find_program(OBJREC_VALGRIND_EXE valgrind REQUIRED)
objrec_integration_test(integration_ros2_xcdr_test ros2_xcdr_test.cpp)
target_compile_definitions(integration_ros2_xcdr_test PRIVATE
  OBJREC_VALGRIND="${OBJREC_VALGRIND_EXE}"
  OBJREC_XCDR2_INPUT="${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/ros2_msgs/regress-xcdr2-camera-info-normalize-overrun")
objrec_integration_test(integration_lifecycle_test lifecycle_test.cpp)
objrec_integration_test(integration_limits_test limits_test.cpp)
# DDS Security: the real tools with identity folders of scripts/make-security.sh (needs openssl).
objrec_integration_test(integration_security_test security_test.cpp)
target_compile_definitions(integration_security_test PRIVATE
  OBJREC_MAKE_SECURITY="${PROJECT_SOURCE_DIR}/scripts/make-security.sh")
objrec_integration_test(integration_record_replay_test record_replay_test.cpp)
target_link_libraries(integration_record_replay_test PRIVATE objrec_recording nlohmann_json::nlohmann_json)
target_compile_definitions(integration_record_replay_test PRIVATE
  OBJREC_RECORD_EXE="$<TARGET_FILE:objrec-record>" OBJREC_REPLAY_EXE="$<TARGET_FILE:objrec-replay>")
add_dependencies(integration_record_replay_test objrec-record objrec-replay)
# The ROS 2 image topics (stereo pair, depth image) with a generated table-top scene (tests/unit/stereo).
if(TARGET objrec_stereo_testing)
  objrec_integration_test(integration_ros2_images_test ros2_images_test.cpp)
  target_link_libraries(integration_ros2_images_test PRIVATE objrec_stereo_testing)
endif()
# Underwater images over DDS and ROS 2 (issue 11 section 3): IMAGE requests, objrec-recognize --image --service,
# /objrec/image -> /objrec/detections_2d, on a real TrashCan frame.
objrec_integration_test(integration_underwater_image_test underwater_image_test.cpp)
target_link_libraries(integration_underwater_image_test PRIVATE objrec_dds_images objrec_underwater nlohmann_json::nlohmann_json opencv_imgcodecs)
# Faults (issue 12 section 3): the service killed during live enrolment, a full and a locked database (the test
# holds the lock through the SQLite C API); clients that die, a service restarted under clients, a slow reader,
# SIGTERM under load.
objrec_integration_test(integration_faults_db_test faults_db_test.cpp)
target_link_libraries(integration_faults_db_test PRIVATE SQLite::SQLite3)
objrec_integration_test(integration_faults_clients_test faults_clients_test.cpp)
# Several instances on one domain (issue 15 section 1): each request answered once, also across a kill -9.
objrec_integration_test(integration_fleet_test fleet_test.cpp)
# A database in shards (issue 15 section 3): objrec-enroll split, one instance per shard, answers merged by the client.
objrec_integration_test(integration_shards_test shards_test.cpp)
target_link_libraries(integration_shards_test PRIVATE nlohmann_json::nlohmann_json)
# Two hosts (issue 15 section 4): network namespaces joined by a veth pair, unicast peers (docs/deployment.md),
# a link cut mid-run. Needs root (ip netns), as CI and the development machines have.
add_test(NAME Fleet.AcrossNamespacesALinkCutMidRunFailsOverToTheOtherHost
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/netns_fleet.sh $<TARGET_FILE:objrec-service>
                 $<TARGET_FILE:objrec-recognize> $<TARGET_FILE:objrec-enroll> $<TARGET_FILE:objrec-datagen>)
set_tests_properties(Fleet.AcrossNamespacesALinkCutMidRunFailsOverToTheOtherHost PROPERTIES TIMEOUT 300)
