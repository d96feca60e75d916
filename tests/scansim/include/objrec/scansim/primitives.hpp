// The occluders of objrec-scansim's queries (never enrolled, never one of the meshes): unit-size primitives that a
// Placement scales to the drawn size.
#pragma once

#include "objrec/scansim/raycaster.hpp"

#include <string>

namespace objrec::scansim {

/// Axis-aligned cube of side 1 centred at the origin (12 triangles).
Mesh unitBox();
/// Cylinder of diameter 1 and height 1 about z, centred at the origin, closed by two caps.
Mesh unitCylinder(int segments = 64);
/// Sphere of diameter 1 centred at the origin: an icosahedron subdivided `levels` times, projected onto the sphere.
Mesh unitSphere(int levels = 3);

}  // namespace objrec::scansim
