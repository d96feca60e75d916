// Fuzz target: an objrec-record recording file through RecordingReader, every record then through
// fromPointCloud2 as objrec-replay does.
#include "fuzz.hpp"

#include "objrec/cloud_io.hpp"
#include "objrec/error.hpp"
#include "objrec/recording.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace objrec;
  static const fuzz::ScratchFile file(".objrec");
  file.write(data, size);
  try {
    RecordingReader reader(file.path());
    while (auto r = reader.next()) {
      try {
        fuzz::requireConsistent(fromPointCloud2(r->cloud.view()));
      } catch (const Error&) {
        // A record whose cloud is unusable: replay reports it and goes on.
      }
    }
  } catch (const Error&) {
  }
  return 0;
}
