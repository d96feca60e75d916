// The corpus replay of the normal build: feeds every file under the given folders (or the given files) to the
// harness's LLVMFuzzerTestOneInput, as libFuzzer would, without libFuzzer. A crash, an abort from an invariant or
// an escaping exception fails the ctest; so does a corpus folder with no files (a harness that tests nothing).
#include "fuzz.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <vector>

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  std::vector<fs::path> files;
  for (int i = 1; i < argc; ++i) {
    const fs::path p(argv[i]);
    if (fs::is_directory(p)) {
      for (const auto& e : fs::recursive_directory_iterator(p))
        if (e.is_regular_file()) files.push_back(e.path());
    } else if (fs::is_regular_file(p)) {
      files.push_back(p);
    } else {
      std::cerr << "replay: '" << p.string() << "' is neither a file nor a folder\n";
      return 2;
    }
  }
  if (files.empty()) {
    std::cerr << "replay: no corpus files given\n";
    return 2;
  }
  std::sort(files.begin(), files.end());  // a deterministic order, so a failure names the same file every run
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::cout << "replay: " << f.string() << " (" << bytes.size() << " bytes)" << std::endl;
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  }
  std::cout << "replay: " << files.size() << " inputs, no failure\n";
  return 0;
}
