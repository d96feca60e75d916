# objrec_idl: the DDS types. idlc (CycloneDDS's idlc_generate) turns the IDL into C, compiled here as C, once.
#   ros2/    the ROS 2 wire-compatible subset (docs/ros2-wire.md): builtin_interfaces, std_msgs, geometry_msgs,
#            sensor_msgs, vision_msgs 3.x -- type names <pkg>::msg::dds_::<Name>_, every struct @final (XCDR1)
#   objrec/  objrec's own request / result / enrolment / catalogue / status types (objrec::msg::dds_)
# Only the DDS adapters (service/dds, clients/dds) link this; objrec_core never does.
set(OBJREC_IDL_FILES
  ros2/builtin_interfaces.idl
  ros2/std_msgs.idl
  ros2/geometry_msgs.idl
  ros2/sensor_msgs.idl
  ros2/vision_msgs.idl
  objrec/objrec_msgs.idl)
idlc_generate(TARGET objrec_idl_generated
  FILES ${OBJREC_IDL_FILES}
  INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}/ros2
  DEFAULT_EXTENSIBILITY final)

# The generated sources reach only this library (PRIVATE), so they are compiled once, as C.
add_library(objrec_idl STATIC)
target_link_libraries(objrec_idl PRIVATE objrec_idl_generated PUBLIC CycloneDDS::ddsc)
target_include_directories(objrec_idl PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
set_target_properties(objrec_idl PROPERTIES LINKER_LANGUAGE C)
