// Fuzz target: a .ply file through objrec's loader (loadCloud), which validates the header before PCL parses.
#include "fuzz.hpp"

#include "objrec/cloud_io.hpp"
#include "objrec/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const objrec::fuzz::ScratchFile file(".ply");
  file.write(data, size);
  try {
    objrec::fuzz::requireConsistent(objrec::loadCloud(file.path()));
  } catch (const objrec::Error&) {
    // Refused with a message naming the problem: the expected outcome for most inputs.
  }
  return 0;
}
