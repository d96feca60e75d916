// The procedural catalogue: every shape builds, is household sized, centred, and has a stable snake_case name.
#include "objrec/datagen/shapes.hpp"
#include "objrec/error.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <regex>
#include <set>

namespace objrec::datagen {
namespace {

TEST(datagenShapes, CatalogueHasTheRequiredShapesWithDistinctSnakeCaseNames) {
  std::set<std::string> names;
  const std::regex snake("[a-z][a-z0-9_]*");
  for (const auto& s : shapeCatalogue()) {
    EXPECT_TRUE(std::regex_match(s.name, snake)) << s.name;
    EXPECT_TRUE(names.insert(s.name).second) << "duplicate " << s.name;
    EXPECT_FALSE(s.description.empty());
  }
  for (const char* required : {"cereal_box", "tea_box", "cube", "bottle", "can", "mug", "bowl", "hammer", "wrench",
                               "spray_bottle", "detergent_bottle", "cone", "torus", "ball", "pyramid", "l_bracket",
                               "drill", "mallet", "screwdriver"})
    EXPECT_EQ(names.count(required), 1u) << required;
}

TEST(datagenShapes, EveryShapeIsClosedEnoughCentredAndHouseholdSized) {
  for (const auto& s : shapeCatalogue()) {
    SCOPED_TRACE(s.name);
    const Mesh m = makeShape(s.name);
    ASSERT_FALSE(m.empty());
    EXPECT_NO_THROW(validateMesh(m, s.name));
    const Aabb b = meshBounds(m);
    EXPECT_LT(b.center().norm(), 1e-5f) << "origin must be the bounding-box centre";
    EXPECT_GE(b.size().maxCoeff(), 0.10f);
    EXPECT_LE(b.size().maxCoeff(), 0.32f);
    EXPECT_GT(meshArea(m), 0.005);
  }
}

/// Largest distance from a rotated vertex to the nearest original vertex (0 when R maps the mesh onto itself).
float symmetryResidual(const Mesh& m, const Eigen::Matrix3f& R) {
  float worst = 0;
  for (const auto& v : m.vertices) {
    const Eigen::Vector3f r = R * v;
    float best = std::numeric_limits<float>::infinity();
    for (const auto& w : m.vertices) best = std::min(best, (w - r).squaredNorm());
    worst = std::max(worst, std::sqrt(best));
  }
  return worst;
}

TEST(datagenShapes, DeclaredSymmetriesHoldAndUndeclaredOnesDoNot) {
  using AA = Eigen::AngleAxisf;
  const float pi = 3.14159265f;
  const Eigen::Matrix3f x180 = AA(pi, Eigen::Vector3f::UnitX()).toRotationMatrix(),
                        y180 = AA(pi, Eigen::Vector3f::UnitY()).toRotationMatrix(),
                        z180 = AA(pi, Eigen::Vector3f::UnitZ()).toRotationMatrix(),
                        z90 = AA(pi / 2, Eigen::Vector3f::UnitZ()).toRotationMatrix(),
                        x90 = AA(pi / 2, Eigen::Vector3f::UnitX()).toRotationMatrix(),
                        z45 = AA(pi / 4, Eigen::Vector3f::UnitZ()).toRotationMatrix();  // maps 32/48/72-gons onto themselves
  for (const auto& s : shapeCatalogue()) {
    SCOPED_TRACE(s.name + " " + s.symmetry);
    const Mesh m = makeShape(s.name);
    std::vector<Eigen::Matrix3f> must;
    if (s.symmetry == "d2") must = {x180, y180, z180};
    else if (s.symmetry == "octahedral") must = {x90, z90};
    else if (s.symmetry == "c2_z") must = {z180};
    else if (s.symmetry == "c4_z") must = {z90};
    else if (s.symmetry == "revolution_z") must = {z45};
    else if (s.symmetry == "revolution_z+flip") must = {z45, x180};
    else if (s.symmetry == "sphere") {
      // A UV sphere's vertex grid is not mapped onto itself by every rotation: check the radius instead.
      const float r = m.vertices.front().norm();
      for (const auto& v : m.vertices) EXPECT_NEAR(v.norm(), r, 1e-5f);
    } else {
      ASSERT_EQ(s.symmetry, "none");
    }
    for (const auto& R : must) EXPECT_LT(symmetryResidual(m, R), 1e-4f);
    if (s.symmetry == "none") {
      for (const auto& R : {x180, y180, z180}) EXPECT_GT(symmetryResidual(m, R), 0.005f);
    }
  }
}

TEST(datagenShapes, BoxesHaveTheirNamedSizes) {
  const Aabb b = meshBounds(makeShape("cereal_box"));
  EXPECT_NEAR(b.size().x(), 0.19f, 1e-6);
  EXPECT_NEAR(b.size().y(), 0.07f, 1e-6);
  EXPECT_NEAR(b.size().z(), 0.28f, 1e-6);
}

TEST(datagenShapes, CylindersAreFinelyTessellated) {
  // A 48-segment ring deviates from the circle by r (1 - cos(pi / 48)) = 0.2 % of r.
  const Mesh c = makeCylinder(0.05f, 0.1f);
  EXPECT_EQ(c.vertices.size(), 2u + 2u * 48u);
  EXPECT_EQ(c.triangles.size(), 4u * 48u);
}

TEST(datagenShapes, VariantsAreDeterministicAndDifferent) {
  const Mesh a = makeShape("mug_v3"), b = makeShape("mug_v3"), c = makeShape("mug_v4"), nominal = makeShape("mug");
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  for (std::size_t i = 0; i < a.vertices.size(); ++i) ASSERT_EQ(a.vertices[i], b.vertices[i]);
  const Eigen::Vector3f sa = meshBounds(a).size(), sc = meshBounds(c).size(), sn = meshBounds(nominal).size();
  EXPECT_GT((sa - sc).norm(), 1e-3f);
  EXPECT_GT((sa - sn).norm(), 1e-3f);
  EXPECT_LT((sa - sn).cwiseAbs().maxCoeff(), 0.3f * sn.maxCoeff());
  EXPECT_TRUE(isCatalogueShape("mug_v3"));
  EXPECT_EQ(splitVariantName("tea_box_v12"), std::make_pair(std::string("tea_box"), 12));
  EXPECT_EQ(splitVariantName("tea_box"), std::make_pair(std::string("tea_box"), 0));
}

TEST(datagenShapes, UnknownNameIsNotFoundAndListsTheCatalogue) {
  try {
    makeShape("teapot");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::NotFound);
    EXPECT_NE(std::string(e.what()).find("cereal_box"), std::string::npos);
  }
  EXPECT_FALSE(isCatalogueShape("teapot"));
}

TEST(datagenShapes, ExtrusionOfConcaveOutlineHasTheRightArea) {
  // An L of area 3 (three unit squares), height 1: caps 2 x 3, sides = perimeter 8 x 1.
  const Mesh m = makeExtrusion({{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}}, 0, 1);
  EXPECT_NEAR(meshArea(m), 6.0 + 8.0, 1e-5);
}

}  // namespace
}  // namespace objrec::datagen
