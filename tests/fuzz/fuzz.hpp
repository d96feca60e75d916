// What every fuzz harness shares. A harness defines LLVMFuzzerTestOneInput; libFuzzer calls it in the fuzz build
// (OBJREC_FUZZ=ON), replay_main.cpp calls it for every corpus file in the normal build's ctest.
//
// The contract each harness checks: a decoder either returns something consistent or throws objrec::Error
// naming the problem. Any other exception, a crash, a leak or undefined behaviour is a finding; so is a decoded
// value that breaks the documented invariants (fuzz::require aborts then, which libFuzzer reports as a crash).
#pragma once

#include "objrec/cloud.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace objrec::fuzz {

/// Aborts with `what` when `ok` is false: an invariant of a decoded value did not hold.
inline void require(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz invariant failed: %s\n", what);
  std::abort();
}

/// The invariants of cloud.hpp: one entry per pixel when organized, attributes empty or aligned with points.
inline void requireConsistent(const PointCloud& cloud) {
  require(!cloud.empty(), "a decoded cloud is empty (decoders refuse empty clouds)");
  require(cloud.height >= 1, "cloud height is 0");
  if (cloud.organized()) require(std::size_t(cloud.width) * cloud.height == cloud.size(), "organized cloud: width x height != points");
  require(cloud.rgb.empty() || cloud.rgb.size() == cloud.size(), "rgb not aligned with points");
  require(cloud.intensity.empty() || cloud.intensity.size() == cloud.size(), "intensity not aligned with points");
}

/// A file of this process for decoders that read paths (removed at exit). One per extension and process, so
/// parallel fuzzing jobs do not share it.
class ScratchFile {
 public:
  explicit ScratchFile(const std::string& extension);
  ~ScratchFile();
  /// Replaces the file's contents with `size` bytes at `data`.
  void write(const std::uint8_t* data, std::size_t size) const;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace objrec::fuzz
