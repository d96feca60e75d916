// Readers for meshes of real objects: OFF (ASCII, as in the CGAL data set of Debian's libcgal-demo package)
// and STL (ASCII or binary). See fetch-meshes.sh for getting the CGAL meshes.
#pragma once

#include "objrec/datagen/mesh.hpp"

#include <string>
#include <vector>

namespace objrec::datagen {

/// Reads an ASCII OFF file (also the COFF/NOFF/CNOFF variants: extra per-vertex or per-face values are
/// ignored). Polygons with more than three corners are split into a triangle fan. '#' starts a comment.
/// Units are kept as in the file. Throws Error(NotFound) for a missing file, Error(InvalidInput) for a malformed
/// one (the message names the file and the line).
Mesh loadOff(const std::string& path);

/// Reads an STL file, ASCII ("solid ... facet normal ... vertex ...") or binary (80-byte header, uint32
/// triangle count, 50 bytes per triangle, little-endian). Vertices are not merged. Throws like loadOff.
Mesh loadStl(const std::string& path);

/// Chooses the reader by extension (.off or .stl, case-insensitive); Error(InvalidInput) for anything else.
Mesh loadMesh(const std::string& path);

/// Loads a mesh and normalizes it (normalizeMesh): bounding-box centre at the origin, largest extent
/// `largest_extent_m` metres. The file's own axes are kept, so "up" is whatever the file's z is.
Mesh loadMeshNormalized(const std::string& path, float largest_extent_m);

/// Finds `<dir>/<name>.off` or `<dir>/<name>.stl` (OFF preferred); empty string when neither exists.
std::string findMeshFile(const std::string& dir, const std::string& name);

/// Names (file stems, lower case) of the .off/.stl meshes directly in `dir`, sorted; empty if `dir` is absent.
std::vector<std::string> listMeshFiles(const std::string& dir);

}  // namespace objrec::datagen
