#include "objrec/datagen/mesh_io.hpp"

#include "objrec/error.hpp"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace objrec::datagen {
namespace {

namespace fs = std::filesystem;

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::ifstream openOrThrow(const std::string& path, std::ios::openmode mode) {
  if (!fs::exists(path)) throw Error(ErrorCode::NotFound, "mesh file '" + path + "' does not exist");
  std::ifstream in(path, mode);
  if (!in) throw Error(ErrorCode::Io, "mesh file '" + path + "' could not be opened");
  return in;
}

/// Line reader that strips '#' comments and skips blank lines, counting lines for error messages.
class OffLines {
 public:
  OffLines(std::istream& in, std::string path) : in_(in), path_(std::move(path)) {}
  /// Next non-empty line (comment stripped); false at end of file.
  bool next(std::istringstream& out) {
    std::string line;
    while (std::getline(in_, line)) {
      ++line_no_;
      if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      out.clear();
      out.str(line);
      return true;
    }
    return false;
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(ErrorCode::InvalidInput,
                "OFF file '" + path_ + "', line " + std::to_string(line_no_) + ": " + what);
  }

 private:
  std::istream& in_;
  std::string path_;
  int line_no_ = 0;
};

}  // namespace

Mesh loadOff(const std::string& path) {
  std::ifstream in = openOrThrow(path, std::ios::in);
  OffLines lines(in, path);
  std::istringstream ls;
  if (!lines.next(ls)) lines.fail("empty file");
  // Header: an optional keyword ending in "OFF" (OFF, COFF, NOFF, CNOFF, STOFF); the counts may follow on
  // the same line or on the next one.
  std::string first;
  ls >> first;
  long nv = -1, nf = -1, ne = 0;
  const std::string key = lower(first);
  if (key.size() >= 3 && key.compare(key.size() - 3, 3, "off") == 0) {
    // "4OFF" (4-D) and "nOFF" (n-D) are not 3-D meshes; NOFF/COFF only add per-vertex values.
    if (key.find('4') != std::string::npos || first.rfind("nOFF", 0) == 0)
      lines.fail("unsupported OFF variant '" + first + "'");
    if (!(ls >> nv)) {
      if (!lines.next(ls)) lines.fail("missing vertex/face counts");
      ls >> nv;
    }
  } else {  // no keyword: the first line holds the counts
    ls.clear();
    ls.seekg(0);
    ls >> nv;
  }
  if (!(ls >> nf)) lines.fail("missing vertex/face counts");
  ls >> ne;
  if (nv <= 0 || nf <= 0 || nv > 50'000'000 || nf > 50'000'000) lines.fail("implausible vertex/face counts");
  Mesh mesh;
  mesh.vertices.reserve(static_cast<std::size_t>(nv));
  for (long i = 0; i < nv; ++i) {
    if (!lines.next(ls)) lines.fail("file ends after " + std::to_string(i) + " of " + std::to_string(nv) + " vertices");
    Eigen::Vector3f v;
    if (!(ls >> v.x() >> v.y() >> v.z())) lines.fail("vertex needs three numbers");
    mesh.vertices.push_back(v);
  }
  mesh.triangles.reserve(static_cast<std::size_t>(nf));
  std::vector<int> corners;
  for (long i = 0; i < nf; ++i) {
    if (!lines.next(ls)) lines.fail("file ends after " + std::to_string(i) + " of " + std::to_string(nf) + " faces");
    int n = 0;
    if (!(ls >> n) || n < 3 || n > 1000) lines.fail("face needs a corner count >= 3");
    corners.resize(static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k) {
      if (!(ls >> corners[static_cast<std::size_t>(k)])) lines.fail("face has fewer indices than its count");
      if (corners[static_cast<std::size_t>(k)] < 0 || corners[static_cast<std::size_t>(k)] >= nv)
        lines.fail("face index out of range");
    }
    for (int k = 1; k + 1 < n; ++k)  // triangle fan
      mesh.triangles.emplace_back(corners[0], corners[static_cast<std::size_t>(k)], corners[static_cast<std::size_t>(k + 1)]);
  }
  validateMesh(mesh, "OFF file '" + path + "'");
  return mesh;
}

namespace {

Mesh parseBinaryStl(const std::string& path, const std::string& data) {
  std::uint32_t n = 0;
  std::memcpy(&n, data.data() + 80, 4);  // little-endian on every platform this project targets
  if (data.size() < 84 + 50ull * n)
    throw Error(ErrorCode::InvalidInput, "STL file '" + path + "': binary file shorter than its " +
                                             std::to_string(n) + " triangles");
  Mesh mesh;
  mesh.vertices.reserve(3ull * n);
  mesh.triangles.reserve(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    const char* rec = data.data() + 84 + 50ull * i;
    float f[12];
    std::memcpy(f, rec, sizeof f);
    const int base = static_cast<int>(mesh.vertices.size());
    for (int k = 0; k < 3; ++k) mesh.vertices.emplace_back(f[3 + 3 * k], f[4 + 3 * k], f[5 + 3 * k]);
    mesh.triangles.emplace_back(base, base + 1, base + 2);
  }
  return mesh;
}

Mesh parseAsciiStl(const std::string& path, const std::string& data) {
  std::istringstream in(data);
  Mesh mesh;
  std::string word;
  int in_facet = 0;
  while (in >> word) {
    const std::string w = lower(word);
    if (w == "vertex") {
      Eigen::Vector3f v;
      if (!(in >> v.x() >> v.y() >> v.z()))
        throw Error(ErrorCode::InvalidInput, "STL file '" + path + "': 'vertex' needs three numbers");
      mesh.vertices.push_back(v);
      ++in_facet;
    } else if (w == "endfacet") {
      if (in_facet != 3)
        throw Error(ErrorCode::InvalidInput, "STL file '" + path + "': facet " +
                                                 std::to_string(mesh.triangles.size()) + " does not have 3 vertices");
      const int base = static_cast<int>(mesh.vertices.size()) - 3;
      mesh.triangles.emplace_back(base, base + 1, base + 2);
      in_facet = 0;
    }
  }
  return mesh;
}

}  // namespace

Mesh loadStl(const std::string& path) {
  std::ifstream in = openOrThrow(path, std::ios::in | std::ios::binary);
  std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // Binary files may also start with "solid" (many exporters do that): trust the size formula first.
  bool binary = false;
  if (data.size() >= 84) {
    std::uint32_t n = 0;
    std::memcpy(&n, data.data() + 80, 4);
    binary = data.size() == 84 + 50ull * n;
  }
  if (!binary && lower(data.substr(0, 5)) != "solid")
    binary = data.size() >= 84;  // no "solid": binary, maybe with trailing bytes
  Mesh mesh = binary ? parseBinaryStl(path, data) : parseAsciiStl(path, data);
  if (mesh.empty()) throw Error(ErrorCode::InvalidInput, "STL file '" + path + "' has no triangles");
  validateMesh(mesh, "STL file '" + path + "'");
  return mesh;
}

Mesh loadMesh(const std::string& path) {
  const std::string ext = lower(fs::path(path).extension().string());
  if (ext == ".off") return loadOff(path);
  if (ext == ".stl") return loadStl(path);
  throw Error(ErrorCode::InvalidInput, "mesh file '" + path + "': unknown extension '" + ext + "' (expected .off or .stl)");
}

Mesh loadMeshNormalized(const std::string& path, float largest_extent_m) {
  Mesh mesh = loadMesh(path);
  try {
    normalizeMesh(mesh, largest_extent_m);
  } catch (const Error& e) {
    throw Error(e.code(), "mesh file '" + path + "': " + e.what());
  }
  return mesh;
}

std::string findMeshFile(const std::string& dir, const std::string& name) {
  for (const char* ext : {".off", ".OFF", ".stl", ".STL"}) {
    const fs::path p = fs::path(dir) / (name + ext);
    if (fs::is_regular_file(p)) return p.string();
  }
  return {};
}

std::vector<std::string> listMeshFiles(const std::string& dir) {
  std::set<std::string> names;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return {};
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string ext = lower(entry.path().extension().string());
    if (entry.is_regular_file() && (ext == ".off" || ext == ".stl")) names.insert(lower(entry.path().stem().string()));
  }
  return {names.begin(), names.end()};
}

}  // namespace objrec::datagen
