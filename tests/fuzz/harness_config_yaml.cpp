// Fuzz target: the config YAML (objrec.yaml): the recognition sections (parseConfig + validateConfig) and the
// stereo section (parseStereoParams + validateStereoParams), as objrec-service reads one file.
#include "fuzz.hpp"

#include "objrec/config.hpp"
#include "objrec/error.hpp"
#include "objrec/stereo/stereo_config.hpp"

#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    objrec::validateConfig(objrec::parseConfig(text, "fuzz.yaml"));
  } catch (const objrec::Error&) {
  }
  try {
    objrec::stereo::validateStereoParams(objrec::stereo::parseStereoParams(text, "fuzz.yaml"));
  } catch (const objrec::Error&) {
  }
  return 0;
}
