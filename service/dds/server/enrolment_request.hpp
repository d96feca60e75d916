// A received EnrolmentRequest -> the EnrolmentChange the model store applies. Apart from server.cpp so that the
// fuzz harness (tests/fuzz) decodes a request exactly as the service does, without a running service.
#pragma once

#include "model_store.hpp"

#include "objrec/cloud_io.hpp"
#include "objrec/dds/types.hpp"

namespace objrec::service {

/// The change `req` asks for, its frames parsed with `limits`. Error(InvalidInput) names the problem: an unknown
/// operation, a missing object/view/dataset_dir, a bad frame (its index and what is wrong), a non-finite
/// viewpoint, negative jobs. Nothing is applied.
EnrolmentChange toEnrolmentChange(const dds::EnrolmentRequestMsg& req, const InputLimits& limits);

}  // namespace objrec::service
