// Parametric primitives: objects known by their shape and size rather than by views (issue 11 section 2). The model
// database stores them (objrec-enroll add-primitive); the recogniser tests every cluster against the enrolled ones
// (PrimitiveParams, objrec/params.hpp). Eigen only.
#pragma once

#include <Eigen/Core>

#include <string>

namespace objrec {

/// The shapes a parametric primitive can have.
enum class PrimitiveShape {
  Cylinder,  ///< radius, optional length; object z along the axis
  Box,       ///< three sides
};
/// "cylinder" or "box": the text stored in the model database and printed by the tools.
const char* toString(PrimitiveShape shape);

/// An object known by its shape and size: a pipe of known radius, a box of known sides. It has no views. The cloud
/// recogniser matches a cylinder by a fit to each cluster (a box is not matched yet); the underwater mono pose
/// (objrec-underwater detect --db --object) takes its size from here.
struct Primitive {
  PrimitiveShape shape = PrimitiveShape::Cylinder;
  double radius = 0;  ///< [m] cylinder: > 0
  double length = 0;  ///< [m] cylinder: > 0, or 0 when not given
  Eigen::Vector3d sides = Eigen::Vector3d::Zero();  ///< [m] box: the three sides (object x, y, z), each > 0

  static Primitive cylinder(double radius, double length = 0);
  static Primitive box(double a, double b, double c);
};

/// An enrolled primitive with its object's name, as the model library holds it.
struct NamedPrimitive {
  std::string object;
  Primitive primitive;
};

}  // namespace objrec
