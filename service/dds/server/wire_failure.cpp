#include "wire_failure.hpp"

#include <exception>
#include <new>

namespace objrec::service {

WireFailure currentFailure(dds::WireStatus (*status_for)(ErrorCode)) {
  try {
    throw;
  } catch (const Error& e) {
    return {status_for(e.code()), e.what()};
  } catch (const std::bad_alloc&) {
    return {dds::WireStatus::InternalError, "out of memory while processing the request"};
  } catch (const std::exception& e) {
    return {dds::WireStatus::InternalError, std::string("unexpected error: ") + e.what()};
  } catch (...) {
    return {dds::WireStatus::InternalError, "unexpected error of unknown type"};
  }
}

}  // namespace objrec::service
