#include "objrec/error.hpp"

namespace objrec {

const char* toString(ErrorCode code) {
  switch (code) {
    case ErrorCode::InvalidInput: return "invalid input";
    case ErrorCode::NotFound: return "not found";
    case ErrorCode::Database: return "database error";
    case ErrorCode::Busy: return "database busy";
    case ErrorCode::Io: return "i/o error";
    case ErrorCode::Config: return "configuration error";
    case ErrorCode::Timeout: return "deadline exceeded";
    case ErrorCode::Internal: return "internal error";
  }
  return "error";
}

int exitCodeFor(ErrorCode code) {
  switch (code) {
    case ErrorCode::InvalidInput: return 2;
    case ErrorCode::NotFound: return 3;
    case ErrorCode::Database:
    case ErrorCode::Busy: return 4;  // a database error to scripts, as before the code existed
    case ErrorCode::Io: return 5;
    case ErrorCode::Config: return 6;
    case ErrorCode::Timeout: return 7;
    case ErrorCode::Internal: return 70;
  }
  return 1;
}

}  // namespace objrec
