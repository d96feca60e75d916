// One exception type for every failure a caller can act on. The message names the problem in words a user
// understands ("cloud has 0 finite points"), the code says which class of problem it is, so that the CLI tools
// pick an exit code and the service a reply status without parsing text.
#pragma once

#include <stdexcept>
#include <string>

namespace objrec {

enum class ErrorCode {
  InvalidInput,   ///< the caller's data is unusable: malformed cloud, NaN-only, wrong size, bad option
  NotFound,       ///< a file, object or view that does not exist
  Database,       ///< the model database is corrupt, read-only, full, or of a newer schema
  Busy,           ///< the model database stayed locked by another writer longer than the busy timeout: retry
  Io,             ///< a file could not be read or written
  Config,         ///< a configuration file or value is invalid
  Timeout,        ///< the work could not finish within its deadline
  Internal,       ///< a bug: an invariant did not hold
};

const char* toString(ErrorCode code);

class Error : public std::runtime_error {
 public:
  Error(ErrorCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ErrorCode code() const { return code_; }

 private:
  ErrorCode code_;
};

/// Process exit code for a CLI tool that stops on `code` (documented in README: 2 input, 3 not found, ...).
int exitCodeFor(ErrorCode code);

}  // namespace objrec
