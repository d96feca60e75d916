// What a request that failed is answered with: every handler of the service (recognition, IMAGE, the STEREO
// requests' 2-D detections, enrolment) turns what it caught into a wire status and a message in this one way.
#pragma once

#include "objrec/dds/types.hpp"
#include "objrec/error.hpp"

#include <string>

namespace objrec::service {

struct WireFailure {
  dds::WireStatus status = dds::WireStatus::InternalError;
  std::string message;
};

/// The failure of the exception being handled; call it in a catch block only. objrec::Error -> `status_for`
/// (its code) and its message; std::bad_alloc -> INTERNAL_ERROR "out of memory while processing the request";
/// any other exception -> INTERNAL_ERROR "unexpected error: <what()>".
WireFailure currentFailure(dds::WireStatus (*status_for)(ErrorCode));

}  // namespace objrec::service
