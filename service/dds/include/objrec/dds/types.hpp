// The IDL types (idl/, generated C) and their TypeSupport: which topic descriptor goes with which C struct.
#pragma once

#include "objrec/dds/dds.hpp"

#include "objrec_msgs.h"
#include "sensor_msgs.h"
#include "vision_msgs.h"

#define OBJREC_DDS_TYPE_SUPPORT(T)                                            \
  template <>                                                                 \
  struct TypeSupport<T> {                                                     \
    static const dds_topic_descriptor_t* descriptor() { return &T##_desc; }   \
  };

namespace objrec::dds {

// ROS 2 wire types
using PointCloud2Msg = sensor_msgs_msg_dds__PointCloud2_;
using PointFieldMsg = sensor_msgs_msg_dds__PointField_;
using Detection3DArrayMsg = vision_msgs_msg_dds__Detection3DArray_;
using Detection3DMsg = vision_msgs_msg_dds__Detection3D_;
using HypothesisWithPoseMsg = vision_msgs_msg_dds__ObjectHypothesisWithPose_;
using Detection2DArrayMsg = vision_msgs_msg_dds__Detection2DArray_;
using Detection2DMsg = vision_msgs_msg_dds__Detection2D_;
using HeaderMsg = std_msgs_msg_dds__Header_;
using PoseMsg = geometry_msgs_msg_dds__Pose_;
using PointMsg = geometry_msgs_msg_dds__Point_;

// objrec's types
using RecognitionRequestMsg = objrec_msg_dds__RecognitionRequest_;
using RecognitionResultMsg = objrec_msg_dds__RecognitionResult_;
using RequestOptionsMsg = objrec_msg_dds__RequestOptions_;
using DetectionMsg = objrec_msg_dds__Detection_;
using CandidateMsg = objrec_msg_dds__Candidate_;
using StageTimingsMsg = objrec_msg_dds__StageTimings_;
using EvidenceMsg = objrec_msg_dds__Evidence_;
using EnrolmentRequestMsg = objrec_msg_dds__EnrolmentRequest_;
using EnrolmentReplyMsg = objrec_msg_dds__EnrolmentReply_;
using CatalogueMsg = objrec_msg_dds__Catalogue_;
using CatalogueViewMsg = objrec_msg_dds__CatalogueView_;
using ServiceStatusMsg = objrec_msg_dds__ServiceStatus_;
using ImageResultMsg = objrec_msg_dds__ImageResult_;
using ImageDetectionMsg = objrec_msg_dds__ImageDetection_;
using MonoPoseMsg = objrec_msg_dds__MonoPose_;
using ServiceMemberMsg = objrec_msg_dds__ServiceMember_;

OBJREC_DDS_TYPE_SUPPORT(sensor_msgs_msg_dds__PointCloud2_)
OBJREC_DDS_TYPE_SUPPORT(vision_msgs_msg_dds__Detection3DArray_)
OBJREC_DDS_TYPE_SUPPORT(vision_msgs_msg_dds__Detection2DArray_)
OBJREC_DDS_TYPE_SUPPORT(objrec_msg_dds__ImageResult_)
OBJREC_DDS_TYPE_SUPPORT(objrec_msg_dds__RecognitionRequest_)
OBJREC_DDS_TYPE_SUPPORT(objrec_msg_dds__RecognitionResult_)
OBJREC_DDS_TYPE_SUPPORT(objrec_msg_dds__EnrolmentRequest_)
OBJREC_DDS_TYPE_SUPPORT(objrec_msg_dds__EnrolmentReply_)
OBJREC_DDS_TYPE_SUPPORT(objrec_msg_dds__Catalogue_)
OBJREC_DDS_TYPE_SUPPORT(objrec_msg_dds__ServiceStatus_)
OBJREC_DDS_TYPE_SUPPORT(objrec_msg_dds__ServiceMember_)

/// Wire status codes (Status_Constants in objrec_msgs.idl).
enum class WireStatus : std::uint8_t {
  Ok = objrec_msg_dds__Status_Constants_OK,
  NoMatch = objrec_msg_dds__Status_Constants_NO_MATCH,
  InvalidInput = objrec_msg_dds__Status_Constants_INVALID_INPUT,
  Overloaded = objrec_msg_dds__Status_Constants_OVERLOADED,
  DeadlineExceeded = objrec_msg_dds__Status_Constants_DEADLINE_EXCEEDED,
  InternalError = objrec_msg_dds__Status_Constants_INTERNAL_ERROR,
  NotFound = objrec_msg_dds__Status_Constants_NOT_FOUND,
  DatabaseError = objrec_msg_dds__Status_Constants_DATABASE_ERROR,
  Busy = objrec_msg_dds__Status_Constants_BUSY,
};

}  // namespace objrec::dds
