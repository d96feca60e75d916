#include "enrolment_request.hpp"

#include "objrec/dds/convert.hpp"
#include "objrec/error.hpp"

#include <string>

namespace objrec::service {

EnrolmentChange toEnrolmentChange(const dds::EnrolmentRequestMsg& req, const InputLimits& limits) {
  EnrolmentChange c;
  c.object = dds::str(req.object);
  c.view = dds::str(req.view);
  c.replace = req.replace;
  switch (req.operation) {
    case objrec_msg_dds__EnrolmentOp_Constants_ADD_VIEW: {
      c.op = EnrolmentChange::Op::AddView;
      // A NULL buffer with a non-zero length is a malformed sample, not frames to read.
      const std::uint32_t n_frames = req.frames._buffer ? req.frames._length : 0;
      if (n_frames == 0) throw Error(ErrorCode::InvalidInput, "add_view needs at least one frame");
      for (std::uint32_t i = 0; i < n_frames; ++i) {
        try {
          c.frames.push_back(fromPointCloud2(dds::viewOf(req.frames._buffer[i]), limits));
        } catch (const Error& e) {
          throw Error(e.code(), "frame " + std::to_string(i) + ": " + e.what());
        }
      }
      if (req.has_viewpoint) {
        // Checked as double: a double beyond float's range would make the cast to float undefined.
        const Eigen::Vector3d v(req.viewpoint.x, req.viewpoint.y, req.viewpoint.z);
        if (!(v.cwiseAbs().maxCoeff() <= limits.max_abs_coordinate))
          throw Error(ErrorCode::InvalidInput, "viewpoint has non-finite numbers or lies beyond the input limit (" +
                                                   std::to_string(limits.max_abs_coordinate) + " m)");
        c.viewpoint = v.cast<float>();
      }
      c.register_view = req.register_view;
      c.source = dds::str(req.source);
      if (c.source.empty()) c.source = "dds:" + dds::str(req.client_id);
      break;
    }
    case objrec_msg_dds__EnrolmentOp_Constants_REMOVE_VIEW:
      c.op = EnrolmentChange::Op::RemoveView;
      if (c.object.empty() || c.view.empty()) throw Error(ErrorCode::InvalidInput, "remove_view needs an object and a view");
      break;
    case objrec_msg_dds__EnrolmentOp_Constants_REMOVE_OBJECT:
      c.op = EnrolmentChange::Op::RemoveObject;
      if (c.object.empty()) throw Error(ErrorCode::InvalidInput, "remove_object needs an object");
      break;
    case objrec_msg_dds__EnrolmentOp_Constants_IMPORT_DATASET:
      c.op = EnrolmentChange::Op::ImportDataset;
      c.dataset_dir = dds::str(req.dataset_dir);
      if (c.dataset_dir.empty()) throw Error(ErrorCode::InvalidInput, "import_dataset needs dataset_dir");
      if (req.jobs < 0) throw Error(ErrorCode::InvalidInput, "jobs must be >= 0 (0 = all cores)");
      c.jobs = req.jobs;
      c.stop_on_error = req.stop_on_error;
      break;
    default:
      throw Error(ErrorCode::InvalidInput, "unknown enrolment operation " + std::to_string(req.operation));
  }
  return c;
}

}  // namespace objrec::service
