// Fuzz target: a dataset's queries.csv through objrec-eval's reader (parseQueriesCsv, splitCsvLine).
#include "fuzz.hpp"

#include "objrec/error.hpp"
#include "objrec/eval/dataset.hpp"

#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    objrec::eval::parseQueriesCsv(text, "fuzz queries.csv");
  } catch (const objrec::Error&) {
  }
  return 0;
}
