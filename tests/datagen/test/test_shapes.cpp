// The procedural catalogue: every shape builds, is household sized, centred, and has a stable snake_case name.
#include "objrec/datagen/shapes.hpp"
#include "objrec/error.hpp"

#include <gtest/gtest.h>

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
