#include "fuzz.hpp"

#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace objrec::fuzz {

ScratchFile::ScratchFile(const std::string& extension) {
  path_ = (std::filesystem::temp_directory_path() / ("objrec-fuzz-" + std::to_string(::getpid()) + extension)).string();
}

ScratchFile::~ScratchFile() {
  std::error_code ec;
  std::filesystem::remove(path_, ec);
}

void ScratchFile::write(const std::uint8_t* data, std::size_t size) const {
  std::ofstream out(path_, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  require(bool(out), "cannot write the scratch file");
}

}  // namespace objrec::fuzz
