// The project's catalogue of procedural household objects (10-30 cm), plus the primitive builders they are made
// of. Every catalogue mesh is in its object frame: origin at the bounding-box centre, z up, metres.
#pragma once

#include "objrec/datagen/mesh.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace objrec::datagen {

// ---- Primitives (each returns a closed surface unless noted) ----

/// Axis-aligned box centred at the origin, sides sx, sy, sz [m].
Mesh makeBox(float sx, float sy, float sz);
/// Surface of revolution about z: `profile` holds (radius, z) pairs [m]; a radius of 0 makes a pole vertex.
/// The surface is closed when the profile starts and ends on the axis. `phase` [rad] rotates the rings
/// (a 4-segment lathe with phase pi/4 is a square pyramid with sides parallel to x and y).
Mesh makeLathe(const std::vector<Eigen::Vector2f>& profile, int segments = 48, float phase = 0.f);
/// Closed cylinder along z, centred at the origin.
Mesh makeCylinder(float radius, float height, int segments = 48);
/// UV sphere centred at the origin.
Mesh makeSphere(float radius, int segments = 48);
/// Torus about z (major radius R, tube radius r). With arc_end - arc_start < 2 pi it is an open arc whose
/// ends are left open (callers bury them in another part), the arc spanning angles [arc_start, arc_end] [rad].
Mesh makeTorus(float R, float r, int major_segments = 64, int minor_segments = 24, float arc_start = 0.f,
               float arc_end = 6.2831853f);
/// Prism: the simple polygon `outline` (x, y) [m], either orientation, extruded along z from z0 to z1.
/// Caps are triangulated by ear clipping, so concave outlines (L, C shapes) are fine; no holes.
Mesh makeExtrusion(const std::vector<Eigen::Vector2f>& outline, float z0, float z1);
/// Rounded rectangle outline (sx by sy, corner radius rr) for makeExtrusion.
std::vector<Eigen::Vector2f> roundedRectangle(float sx, float sy, float rr, int corner_segments = 8);

// ---- Catalogue ----

struct ShapeInfo {
  std::string name;         ///< stable lower_snake_case name, used as the model folder name
  std::string description;  ///< one line for --list-shapes
  /// Proper rotational symmetries of the shape in its frame (for pose errors against the closest symmetric
  /// equivalent): "none"; "revolution_z" (any angle about z); "revolution_z+flip" (and 180 deg about x);
  /// "c2_z" (180 deg about z); "c4_z" (multiples of 90 deg about z); "d2" (180 deg about x, y and z); "octahedral" (the 24 rotations of a
  /// cube); "sphere" (every rotation). Variants keep their shape's symmetry.
  std::string symmetry = "none";
};

/// All catalogue shapes, in a fixed order.
const std::vector<ShapeInfo>& shapeCatalogue();

/// True for a catalogue name ("mug") or a variant name ("mug_v3").
bool isCatalogueShape(const std::string& name);

/// Builds the catalogue shape `name`. A name "<shape>_v<k>" (k >= 1) gives variant k of <shape>: every
/// dimension scaled by an independent factor in [1 - variation, 1 + variation] drawn from a generator seeded by
/// (shape, k), so the same name always gives the same mesh. Throws Error(NotFound) for an unknown name
/// (the message lists the catalogue).
Mesh makeShape(const std::string& name, float variation = 0.2f);

/// The catalogue entry of a shape or variant name; nullptr for other names.
const ShapeInfo* findShape(const std::string& name);

/// "mug_v3" -> {"mug", 3}; "mug" -> {"mug", 0}.
std::pair<std::string, int> splitVariantName(const std::string& name);

}  // namespace objrec::datagen
