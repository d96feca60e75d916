// Fuzz target: objrec's EnrolmentRequest as the service receives it: CDR bytes -> Cyclone's deserialiser ->
// service::toEnrolmentChange, the decoding Server::processEnrolment does before anything touches the database.
#include "cdr.hpp"
#include "fuzz.hpp"

#include "enrolment_request.hpp"

#include "objrec/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace objrec;
  fuzz::CdrSample<dds::EnrolmentRequestMsg> s(objrec_msg_dds__EnrolmentRequest__desc, data, size);
  if (!s.get()) return 0;
  try {
    const service::EnrolmentChange c = service::toEnrolmentChange(*s.get(), InputLimits{});
    for (const PointCloud& f : c.frames) fuzz::requireConsistent(f);
    if (c.op == service::EnrolmentChange::Op::AddView) fuzz::require(!c.frames.empty(), "add_view without frames accepted");
  } catch (const Error&) {
    // Refused with a message naming the problem: the service answers INVALID_INPUT.
  }
  return 0;
}
