// The stereo cylinder fits (seed 000 sections 3.3-3.4) live in objrec_core (objrec/cylinder_fit.hpp, Eigen only),
// so that the cloud recogniser tests clusters against enrolled cylinders with the same fit. This header keeps
// their names in objrec::underwater, where the image pipeline and its tools use them.
#pragma once

#include "objrec/cylinder_fit.hpp"
#include "objrec/underwater/params.hpp"

namespace objrec::underwater {

using ::objrec::axisAngle;
using ::objrec::axisOffset;
using ::objrec::Cloud3f;
using ::objrec::Cylinder;
using ::objrec::CylinderDeParams;
using ::objrec::CylinderFit;
using ::objrec::CylinderFitConfig;
using ::objrec::CylinderFitParams;
using ::objrec::CylinderMethod;
using ::objrec::CylinderPsoParams;
using ::objrec::CylinderRansacParams;
using ::objrec::euclideanDistance;
using ::objrec::fitCylinder;
using ::objrec::makeSyntheticCylinder;
using ::objrec::normalDistance;
using ::objrec::toString;
using ::objrec::reportCylinderFit;
using ::objrec::SyntheticCylinderCloud;
using ::objrec::SyntheticCylinderParams;
using ::objrec::validateCylinderFitConfig;
using ::objrec::weightedDistance;

}  // namespace objrec::underwater
